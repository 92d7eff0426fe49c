# Copyright 2026 pr-singularity-monitor maintainers
#
# Licensed under the Apache License, Version 2.0 (the "License");
# you may not use this file except in compliance with the License.
# You may obtain a copy of the License at
#
#     http://www.apache.org/licenses/LICENSE-2.0
#
# Unless required by applicable law or agreed to in writing, software
# distributed under the License is distributed on an "AS IS" BASIS,
# WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
# See the License for the specific language governing permissions and
# limitations under the License.

"""
The one `main()` of every node: init, spin, exit status and shutdown.

One-line error and exit 1 on bad configuration, clean shutdown on Ctrl-C or an external
shutdown.

A node that carries a safety flag (the monitor) passes `guard`: then no exception from a
callback ends the process (the node is told, latches a stop and spins on), every catchable
signal whose default action ends the process (TERMINATING_SIGNALS: SIGINT, SIGTERM, SIGHUP from a
closed terminal, SIGQUIT, SIGUSR1/2, SIGABRT sent by another process, SIGPIPE, SIGALRM, ...) is
handled here instead of by rclpy (whose handlers shut the context down before the node could
speak), and `last_word` runs on every way out while the context can still publish. SIGKILL
cannot be caught: the state file and the stop topic's DDS deadline cover it.

A configuration error goes to stderr and through the ROS logger of the node that refused it
(its fully qualified logger name, so the console, the ROS log file and /rosout carry it).
"""

from __future__ import annotations

import signal
import sys
import typing

import rclpy
from rclpy.executors import Executor, ExternalShutdownException, SingleThreadedExecutor
import rclpy.logging
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions

from ..errors import ConfigError


TERMINATING_SIGNALS: tuple[int, ...] = tuple(
    getattr(signal, name) for name in (
        'SIGINT', 'SIGTERM', 'SIGHUP', 'SIGQUIT', 'SIGUSR1', 'SIGUSR2', 'SIGABRT', 'SIGPIPE',
        'SIGALRM', 'SIGVTALRM', 'SIGPROF', 'SIGXCPU', 'SIGXFSZ', 'SIGPOLL', 'SIGPWR',
        'SIGSTKFLT', 'SIGTRAP', 'SIGSYS')
    if hasattr(signal, name)) + (
    tuple(range(signal.SIGRTMIN, signal.SIGRTMAX + 1)) if hasattr(signal, 'SIGRTMIN') else ())
"""Signals that end a process by default and can be caught when another process sends them
(POSIX, Linux; the real-time ones included). The fault signals a process raises itself
(SIGSEGV, SIGBUS, SIGFPE, SIGILL) are left to the interpreter: after one, nothing can be trusted
to publish (the stop topic's deadline tells a subscriber)."""


class _Stop:
    """Set by the signal handlers; polled by the guarded spin loop."""

    def __init__(self) -> None:
        self.signal: int | None = None

    def __call__(self, signum: int, _frame: typing.Any) -> None:
        self.signal = signum


def guarded_spin(node: Node, executor: Executor, on_error: typing.Callable[[BaseException], None],
                 stop: _Stop, period_s: float = 0.05) -> None:
    """
    Spin until a signal or shutdown; an exception out of a callback does not end the loop.

    The exception goes to on_error and the loop goes on (rclpy raises a callback's exception out
    of spin_once).
    """
    while stop.signal is None and executor.context.ok():
        try:
            executor.spin_once(timeout_sec=period_s)
        except (KeyboardInterrupt, ExternalShutdownException):
            raise
        except Exception as err:  # noqa: BLE001 -- any callback fault becomes a latched stop
            on_error(err)


def run_node(name: str, make: typing.Callable[[], Node], args: list[str] | None, *,
             executor: typing.Callable[[], Executor] = SingleThreadedExecutor,
             spin: typing.Callable[[Node, Executor], None] = lambda _n, e: e.spin(),
             errors: tuple[type[BaseException], ...] = (ConfigError,),
             before_destroy: typing.Callable[[Node], None] | None = None,
             guard: typing.Callable[[Node, BaseException], None] | None = None,
             last_word: typing.Callable[[Node], None] | None = None) -> int:
    """
    Run a node; return 0 on a normal end (a signal included), 1 on a refused configuration.

    On a refused configuration one line goes to stderr. With guard, callback
    exceptions go to guard(node, err) instead of ending the process; last_word(node) runs before
    the node is destroyed on every way out.
    """
    stop = _Stop()
    if guard is not None:
        rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
        for signum in TERMINATING_SIGNALS:
            signal.signal(signum, stop)
    else:
        rclpy.init(args=args)
    node = None
    try:
        node = make()
        ex = executor()
        ex.add_node(node)
        if guard is not None:
            guarded_spin(node, ex, lambda err: guard(node, err), stop)
        else:
            spin(node, ex)
    except errors as err:
        print(f'{name}: configuration error: {err}', file=sys.stderr)
        _log_error(err, name, f'configuration error: {err}')
        return 1
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if node is not None:
            if last_word is not None:
                try:
                    last_word(node)
                except Exception as err:  # noqa: BLE001 -- best effort on the way out
                    print(f'{name}: last word failed: {err}', file=sys.stderr)
            if before_destroy is not None:
                before_destroy(node)
            node.destroy_node()
        rclpy.try_shutdown()
    return 0


def failed_node(err: BaseException) -> Node | None:
    """
    Return the Node whose constructor raised err (still alive in the traceback's frames), if any.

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
