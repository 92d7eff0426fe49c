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
Last words on every catchable terminating signal (issue 27), against the monitor executable.

For each signal: the monitor (pr4dof profile) runs clean, so that every output that carries a
stop reads OK; the signal is sent; then each of /singularity/stop, singularity_stop,
singularity_external_stop and singularity_ok must have said "stop" as its last word. The probe
subscribes as their RefPose does (reliable, volatile, depth 1). The monitor's timeouts are long
(60 s) and sample ages up to 1 s are accepted, so no stall of a busy machine can latch a stop
before the signal: the test waits for conditions, never for the scheduler.
"""

from __future__ import annotations

import pathlib
import signal
import subprocess
import time
import typing

import numpy as np
from pr_msgs.msg import PRArrayH, PRBoolH
from pr_singularity_monitor.bench.benchmarks import stop_process
from pr_singularity_monitor.kinematics import Robot
from pr_singularity_monitor.nodes.incident_recorder import IncidentRecorderNode
from pr_singularity_monitor.nodes.qos import RCLCPP_DEFAULT_QOS
from pr_singularity_monitor.nodes.runner import TERMINATING_SIGNALS
import pytest
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rosutil import array_h, overrides, spin_for, spin_until, WAIT_S
from std_msgs.msg import Bool
from test_cli_indices import installed_tool

SAFE = np.array([0.1, 0.7, 0.0, 0.0])
PATIENT = ['-p', 'pose_timeout_s:=60.0', '-p', 'joint_state_timeout_s:=60.0',
           '-p', 'max_sample_age_s:=1.0', '-p', 'max_future_s:=1.0',
           '-p', 'max_stamp_skew_s:=0.5', '-p', 'max_repeated_poses:=0']
"""Start-up and input rules that no stall of this machine shorter than 1 s can trip."""
LISTED = ('SIGINT', 'SIGTERM', 'SIGHUP', 'SIGQUIT', 'SIGUSR1', 'SIGUSR2', 'SIGABRT', 'SIGPIPE',
          'SIGALRM', 'SIGRTMIN', 'SIGSTKFLT')
"""The signals the issue names, and two of those an outside review added; TERMINATING_SIGNALS
holds more (all real-time signals, SIGTRAP, SIGSYS, ...)."""


class TheirSide(Node):
    """Their encoders and synchroniser, and one subscriber per stop-carrying output."""

    def __init__(self, context) -> None:
        super().__init__('their_side', context=context)
        self.pose_pub = self.create_publisher(PRArrayH, 'x_mocap_sync', RCLCPP_DEFAULT_QOS)
        self.joint_pub = self.create_publisher(PRArrayH, 'joint_position', RCLCPP_DEFAULT_QOS)
        self.seen: dict[str, list[bool]] = {}
        for topic, kind in (('singularity/stop', Bool), ('singularity_stop', PRBoolH),
                            ('singularity_external_stop', Bool), ('singularity_ok', PRBoolH)):
            self.seen[topic] = []
            self.create_subscription(kind, topic, lambda m, t=topic: self.seen[t].append(m.data),
                                     RCLCPP_DEFAULT_QOS)

    def last(self) -> dict[str, bool | None]:
        return {t: (v[-1] if v else None) for t, v in self.seen.items()}


OK_STATE = {'singularity/stop': False, 'singularity_stop': False,
            'singularity_external_stop': False, 'singularity_ok': True}
STOP_STATE = {'singularity/stop': True, 'singularity_stop': True,
              'singularity_external_stop': True, 'singularity_ok': False}


def test_every_catchable_terminating_signal_is_handled() -> None:
    handled = set(TERMINATING_SIGNALS)
    assert {getattr(signal, name) for name in LISTED} <= handled
    assert {signal.SIGSTKFLT, signal.SIGTRAP, signal.SIGSYS} <= handled       # sent by others
    assert set(range(signal.SIGRTMIN, signal.SIGRTMAX + 1)) <= handled     # the real-time ones
    assert signal.SIGKILL not in handled and signal.SIGSEGV not in handled
    assert signal.SIGCHLD not in handled and signal.SIGWINCH not in handled  # these end nothing


def launch_monitor(tmp_path: pathlib.Path) -> tuple[subprocess.Popen, pathlib.Path]:
    """Start the installed monitor executable in their profile, its output to a log."""
    log = tmp_path / 'monitor.log'
    with log.open('w') as out:
        proc = subprocess.Popen([str(installed_tool('monitor')), '--ros-args', *PATIENT,
                                 '-p', 'input_profile:=pr4dof',
                                 '-p', f"state_file:={tmp_path / 'state.json'}"],
                                stdout=out, stderr=subprocess.STDOUT)
    return proc, log


class Feeder:
    """Send their safe pose and lengths every 10 ms until a predicate holds (or time is up)."""

    def __init__(self, side: typing.Any, executor: typing.Any, proc: subprocess.Popen,
                 q: np.ndarray) -> None:
        self.side, self.executor, self.proc, self.q, self.k = side, executor, proc, q, 0

    def __call__(self, predicate: typing.Callable[[], bool], timeout: float) -> bool:
        end = time.monotonic() + timeout
        while time.monotonic() < end and self.proc.poll() is None:
            if predicate():
                return True
            self.k += 1
            stamp = time.time()
            self.side.joint_pub.publish(array_h(self.q, stamp, str(self.k)))
            self.side.pose_pub.publish(array_h(SAFE + np.array([1e-7 * (self.k % 5), 0, 0, 0]),
                                               stamp, str(self.k)))
            spin_for(self.executor, 0.01)
        return predicate()


@pytest.mark.parametrize('name', LISTED)
def test_every_signal_leaves_a_stop_on_every_output(ros_context, robot: Robot, tmp_path,
                                                    name: str) -> None:
    side = TheirSide(ros_context)
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(side)
    proc, log = launch_monitor(tmp_path)
    send_until = Feeder(side, executor, proc, robot.inverse(SAFE)[0])

    try:
        assert spin_until(executor, lambda: side.pose_pub.get_subscription_count() > 0
                          or proc.poll() is not None, WAIT_S), 'the monitor never subscribed'
        assert send_until(lambda: side.last() == OK_STATE, WAIT_S), \
            f'never OK: {side.last()}\n{log.read_text(errors="replace")}'
        n = {t: len(v) for t, v in side.seen.items()}
        proc.send_signal(getattr(signal, name))
        assert proc.wait(timeout=WAIT_S) == 0, log.read_text(errors='replace')
        spin_until(executor, lambda: all(len(v) > n[t] and v[-1] is STOP_STATE[t]
                                         for t, v in side.seen.items()), WAIT_S)
        assert side.last() == STOP_STATE, (name, {t: v[n[t]:] for t, v in side.seen.items()})
        assert 'published stop True as the last word' in log.read_text(errors='replace')
    finally:
        stop_process(proc)
        executor.shutdown()
        side.destroy_node()


def test_the_last_word_of_a_monitor_at_ok_is_recorded_as_shutdown(ros_context, robot: Robot,
                                                                  tmp_path) -> None:
    """
    The monitor executable at OK, SIGINT, and the incident recorder beside it (issue 31).

    The last word is a rising edge of the stop with no reason in any status: its incident must
    be named SHUTDOWN, never UNKNOWN nor the start-up stop's NO_DATA. Everything spins on this
    thread, so "which incident is new" is read with no writer running beside the reader.
    """
    side = TheirSide(ros_context)
    rec = IncidentRecorderNode(context=ros_context, parameter_overrides=overrides({
        'incident_dir': str(tmp_path / 'incidents'), 'incident_post_s': 0.3}))
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(side)
    executor.add_node(rec)
    proc, log = launch_monitor(tmp_path)
    send_until = Feeder(side, executor, proc, robot.inverse(SAFE)[0])

    try:
        assert send_until(lambda: side.last() == OK_STATE and rec.recorder.stopped is False
                          and not rec.recorder.pending, WAIT_S), \
            f'never OK: {side.last()}\n{log.read_text(errors="replace")}'
        before = list(rec.written)          # the start-up stop's (NO_DATA) incident, if any
        proc.send_signal(signal.SIGINT)
        assert proc.wait(timeout=WAIT_S) == 0, log.read_text(errors='replace')
        spin_until(executor, lambda: len(rec.written) > len(before), WAIT_S)
        new = [f.name.split('Z_', 1)[-1] for f in rec.written[len(before):]]
        assert new == ['SHUTDOWN'], (new, [f.name for f in before])
        assert rec.recorder.stopped is True and not rec.lost
    finally:
        stop_process(proc)
        executor.shutdown()
        rec.destroy_node()
        side.destroy_node()
