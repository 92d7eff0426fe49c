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
The monitor as a real process over DDS.

SIGKILL and respawn on the same state file, a bad parameter (exit 1, nothing published), the
stop's republish rate, a joint-state publisher that goes away, and an input publisher with
incompatible QoS.
"""

from __future__ import annotations

import json
import math
import pathlib
import signal
import subprocess
import time
import typing

import numpy as np
from pr_singularity_monitor.bench.benchmarks import stop_process
from pr_singularity_monitor.kinematics import Robot
from pr_singularity_monitor.monitoring.decision import Reason
from pr_singularity_monitor.nodes.monitor import MonitorNode
import pytest
from rclpy.clock import ClockType
from rclpy.executors import SingleThreadedExecutor
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rosutil import (JUMPY, overrides, PATIENT, patient_args, Probe, spin_for, spin_until,
                     WAIT_S)
from sensor_msgs.msg import JointState
from std_srvs.srv import Trigger
from test_cli_indices import installed_tool

SAFE = np.array([0.1, 0.7, 0.0, 0.0])
UNSAFE = np.array([0.087, 0.705, math.radians(-3.93), math.radians(3.38)])
PATIENT_ARGS = patient_args(JUMPY)          # these streams jump from safe to singular
"""Monitor processes that no stall of this machine can latch a stale stop in (rosutil.PATIENT):
these tests are about latching, respawns, resets and data flow, not about the timeouts."""


def start_monitor(state_file: pathlib.Path, *extra: str) -> subprocess.Popen:
    return subprocess.Popen([str(installed_tool('monitor')), '--ros-args', *PATIENT_ARGS,
                             '-p', f'state_file:={state_file}', *extra],
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)


def stream(executor, probe: Probe, robot: Robot, x: np.ndarray, seconds: float,
           until: typing.Callable[[], bool] | None = None) -> None:
    """
    Publish live pairs of x every 10 ms for `seconds`, spinning in between.

    With until: until it holds, at most `seconds`.
    """
    end = time.monotonic() + seconds
    q = robot.inverse(x)[0]
    while time.monotonic() < end and not (until is not None and until()):
        stamp = time.time_ns()
        probe.send_joints(q, stamp)
        probe.send_pose(x, stamp)
        spin_for(executor, 0.01)


def run_clear(executor, probe: Probe, robot: Robot) -> None:
    """
    Stream SAFE until the monitor's start-up stop clears by itself; assert that it did.

    With PATIENT_ARGS no stall can latch a stale stop first: no reset, no second try.
    """
    stream(executor, probe, robot, SAFE, WAIT_S, until=lambda: probe.last_stop() is False)
    assert probe.last_stop() is False, probe.status[-1].reason_text if probe.status else ''


def clean(status, x: np.ndarray) -> bool:
    """Tell whether a status judged x and found nothing wrong with it (LATCHED aside)."""
    return (not status.reason & ~(Reason.LATCHED | Reason.PREDICTED)
            and np.allclose(status.pose, x, atol=1e-9))


def stream_clean_window(executor, probe, robot: Robot, window_s: float,
                        x: np.ndarray = SAFE) -> None:
    """
    Stream x until the monitor has held it clean for window_s on its own steady clock.

    The monitor's steady clock and time.monotonic() are one CLOCK_MONOTONIC on this host, and a
    status reaches the probe after the monitor received its pose: so once the first clean
    status of x is here, window_s later (plus one window more for the joint state of that pair,
    which the monitor may take later) the monitor's clean stretch is longer than window_s,
    however late either process ran. A reset then must succeed: one call, no retries.
    """
    n = len(probe.status)
    stream(executor, probe, robot, x, WAIT_S,
           until=lambda: any(clean(s, x) for s in probe.status[n:]))
    assert any(clean(s, x) for s in probe.status[n:]), \
        probe.status[-1].reason_text if len(probe.status) > n else 'no status'
    stream(executor, probe, robot, x, 2 * window_s + 0.1)


def reset(executor, probe: Probe) -> Trigger.Response:
    client = probe.create_client(Trigger, '/singularity/reset')
    assert client.wait_for_service(timeout_sec=WAIT_S)
    future = client.call_async(Trigger.Request())
    executor.spin_until_future_complete(future, timeout_sec=WAIT_S)
    assert future.done(), 'the reset service did not answer'
    return future.result()


@pytest.fixture()
def probe_graph(ros_context):
    probe = Probe(ros_context)
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(probe)
    yield executor, probe
    executor.shutdown()
    probe.destroy_node()


def test_sigkill_and_respawn_keep_a_latched_stop(probe_graph, robot: Robot, tmp_path) -> None:
    executor, probe = probe_graph
    state = tmp_path / 'monitor.json'
    first = start_monitor(state)
    try:
        assert spin_until(executor, lambda: probe.pose_pub.get_subscription_count() > 0,
                          WAIT_S)
        run_clear(executor, probe, robot)
        stream(executor, probe, robot, UNSAFE, WAIT_S, until=lambda: probe.last_stop() is True)
        assert probe.last_stop() is True
        assert json.loads(state.read_text())['stopped'] is True
        first.send_signal(signal.SIGKILL)
        first.wait(timeout=WAIT_S)
    finally:
        stop_process(first)
    assert first.returncode == -signal.SIGKILL

    probe.stops.clear()
    probe.status.clear()
    second = start_monitor(state)
    try:
        assert spin_until(executor, lambda: bool(probe.stops), WAIT_S)  # the respawned node
        # (the killed process's reader may linger in discovery: wait for the new one's status)
        stream(executor, probe, robot, SAFE, WAIT_S, until=lambda: bool(probe.status))
        stream_clean_window(executor, probe, robot, 0.2)  # a long, clean, safe stream
        assert probe.status and all(s.stop for s in probe.status)
        assert probe.stops and all(probe.stops)
        last = probe.status[-1]
        assert last.reason & Reason.LATCHED and last.latched_reason & Reason.DET_BELOW_LIMIT
        response = reset(executor, probe)             # reset_window_s 0.2 (the default)
        assert response.success, response.message
        assert spin_until(executor, lambda: probe.last_stop() is False, WAIT_S)
    finally:
        stop_process(second)
        output = second.stdout.read() if second.stdout else ''
    assert 'latched by a previous run' in output


def test_bad_parameter_exits_1_and_publishes_nothing(probe_graph, tmp_path) -> None:
    executor, probe = probe_graph
    proc = start_monitor(tmp_path / 's.json', '-p', 'det_jd_limit:=-1.0')
    try:
        code = proc.wait(timeout=WAIT_S)
        spin_for(executor, 0.5)       # anything it might have sent before exiting arrives
    finally:
        stop_process(proc)
    assert code == 1
    assert 'det_jd_limit' in proc.stdout.read()
    assert probe.stops == [] and probe.status == []
    proc = start_monitor(tmp_path / 's.json', '-p', 'pose_source:=wishful')
    assert proc.wait(timeout=WAIT_S) == 1
    assert 'pose_source' in proc.stdout.read()


def test_stop_is_republished_at_its_rate(probe_graph, ros_context, tmp_path) -> None:
    executor, probe = probe_graph
    monitor = MonitorNode(context=ros_context, parameter_overrides=overrides(
        {'stop_publish_rate_hz': 20.0, 'state_file': str(tmp_path / 's.json')}))
    executor.add_node(monitor)
    try:
        timers = [t for t in monitor.timers if t.callback == monitor.publish_stop]
        assert len(timers) == 1 and timers[0].timer_period_ns == 50_000_000     # 20 Hz
        assert timers[0].clock.clock_type == ClockType.STEADY_TIME    # not paused with sim time
        assert spin_until(executor, lambda: bool(probe.stops), WAIT_S)
        n, start = len(probe.stops), time.monotonic()
        spin_for(executor, 2.0)
        count, rate = len(probe.stops) - n, (len(probe.stops) - n) / (time.monotonic() - start)
    finally:
        executor.remove_node(monitor)
        monitor.destroy_node()
    # The period is the timer's (above); what the wall clock shows however late this process
    # runs: never faster than the rate (rcl skips a late timer's missed periods, it does not
    # burst), and republished, not only sent on a change (nothing changes here)
    assert rate <= 22.0, rate
    assert count >= 3, count
    assert all(probe.stops)                            # no data: the start-up stop


def test_joint_state_publisher_gone_stops(probe_graph, ros_context, robot: Robot,
                                          tmp_path) -> None:
    executor, probe = probe_graph
    monitor = MonitorNode(context=ros_context, parameter_overrides=overrides(
        {**PATIENT, 'state_file': str(tmp_path / 's.json')}))   # only the publisher goes
    executor.add_node(monitor)
    try:
        assert spin_until(executor, lambda: probe.joint_pub.get_subscription_count() > 0,
                          WAIT_S)
        run_clear(executor, probe, robot)
        probe.destroy_publisher(probe.joint_pub)
        assert spin_until(executor, lambda: probe.last_stop() is True, WAIT_S)
        assert monitor.core.latch.latched & Reason.STALE_INPUT
        assert any('joint state publisher gone' in s for s in monitor.core.stale)
    finally:
        executor.remove_node(monitor)
        monitor.destroy_node()


def test_incompatible_qos_publisher_is_reported(probe_graph, ros_context, tmp_path) -> None:
    executor, probe = probe_graph
    monitor = MonitorNode(context=ros_context, parameter_overrides=overrides(
        {'sensor_qos_reliable': True, 'state_file': str(tmp_path / 's.json')}))
    logged: list[str] = []
    monitor.episodes._logger = type('L', (), {'warning': logged.append, 'info': logged.append})()
    executor.add_node(monitor)
    try:
        probe.create_publisher(JointState, '/joint_states',
                               QoSProfile(depth=5, reliability=ReliabilityPolicy.BEST_EFFORT))
        assert spin_until(executor, lambda: monitor.episodes.active('incompatible_qos'),
                          WAIT_S)
        spin_for(executor, 0.3)
    finally:
        executor.remove_node(monitor)
        monitor.destroy_node()
    assert sum('incompatible QoS' in line for line in logged) == 1
