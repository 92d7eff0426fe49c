"""The one `main()` of every node: init, spin, one-line error and exit 1 on bad configuration,
clean shutdown on Ctrl-C or an external shutdown.

A configuration error goes to stderr and through the ROS logger of the node that refused it
(its fully qualified logger name, so the console, the ROS log file and /rosout carry it).
"""

from __future__ import annotations

import sys
import typing

import rclpy
import rclpy.logging
from rclpy.executors import Executor, ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node

from ..errors import ConfigError


def run_node(name: str, make: typing.Callable[[], Node], args: list[str] | None, *,
             executor: typing.Callable[[], Executor] = SingleThreadedExecutor,
             spin: typing.Callable[[Node, Executor], None] = lambda _n, e: e.spin(),
             errors: tuple[type[BaseException], ...] = (ConfigError,),
             before_destroy: typing.Callable[[Node], None] | None = None) -> int:
    """0 on a normal end; 1 (one line on stderr) when the node refuses its configuration."""
    rclpy.init(args=args)
    node = None
    try:
        node = make()
        ex = executor()
        ex.add_node(node)
        spin(node, ex)
    except errors as err:
        print(f"{name}: configuration error: {err}", file=sys.stderr)
        _log_error(err, name, f"configuration error: {err}")
        return 1
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if node is not None:
            if before_destroy is not None:
                before_destroy(node)
            node.destroy_node()
        rclpy.try_shutdown()
    return 0


def failed_node(err: BaseException) -> Node | None:
    """The Node whose constructor raised err (still alive in the traceback's frames), if any.

    A node refusing its parameters raises from its own __init__, so make() returned nothing;
    its rcl node (and /rosout publisher) exists until the exception is dropped.
    """
    tb = err.__traceback__
    found = None
    while tb is not None:
        candidate = tb.tb_frame.f_locals.get('self')
        if isinstance(candidate, Node):
            found = candidate
        tb = tb.tb_next
    return found


def _log_error(err: BaseException, name: str, text: str) -> None:
    node = failed_node(err)
    try:
        if node is not None:
            node.get_logger().error(text)
            node.destroy_node()
        else:
            rclpy.logging.get_logger(name).error(text)
    except Exception:  # noqa: BLE001 - a logging failure must not hide the stderr line above
        pass
