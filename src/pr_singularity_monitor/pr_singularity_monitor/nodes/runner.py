"""The one `main()` of every node: init, spin, one-line error and exit 1 on bad configuration,
clean shutdown on Ctrl-C or an external shutdown."""

from __future__ import annotations

import sys
import typing

import rclpy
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
