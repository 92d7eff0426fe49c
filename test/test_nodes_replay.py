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

"""Replay -> monitor -> probe: in one executor, and as separate processes over DDS."""

from __future__ import annotations

import math
import os
import pathlib
import subprocess

import numpy as np
from pr_singularity_monitor.bagio import BagError, read_bag
from pr_singularity_monitor.errors import ConfigError
from pr_singularity_monitor.kinematics import Robot
from pr_singularity_monitor.monitoring.decision import judge, Level, Limits, Reason
from pr_singularity_monitor.nodes.pipeline import replay_through_monitor
from pr_singularity_monitor.nodes.replay import parse_remap
from pr_singularity_monitor.sim.ideal import out_and_back, trajectory_bag
import pytest
from rclpy.executors import SingleThreadedExecutor
from rosutil import (PATIENT, Probe, replay_on_fake_clock, ros_params, spin_until, STALL_PROOF,
                     WAIT_S)
from test_cli_indices import installed_tool

SAFE = np.array([0.1, 0.7, 0.0, 0.0])
UNSAFE = np.array([0.087, 0.705, math.radians(-3.93), math.radians(3.38)])
N_POSES = 61

SINGULAR = Reason.DET_BELOW_LIMIT | Reason.OMEGA_BELOW_LIMIT | Reason.AC_POINT


def assert_first_stop(statuses, expected: int) -> None:
    """
    Assert that the stop first rose by the first singular pose, for the singularity.

    Poses and joint states are two topics: a busy machine may deliver the joint state of a
    singular sample (judged as the encoder-tracked pose) before the poses ahead of it, so the
    stop can show on a status a few poses before `expected`, never after it, and always latched
    for the limits (never a stale or bad input stop on this clean stream).
    """
    first = [s.stop for s in statuses].index(True)
    assert first <= expected, (first, statuses[first].reason_text)
    assert statuses[first].latched_reason & SINGULAR, statuses[first].reason_text
    assert not any(s.reason & SINGULAR for s in statuses[:first])


@pytest.fixture()
def bag(tmp_path: pathlib.Path, robot: Robot) -> pathlib.Path:
    return trajectory_bag(tmp_path / 'traj', robot, out_and_back(SAFE, UNSAFE, N_POSES))


def expected_first_stop(robot: Robot, poses: np.ndarray) -> int:
    ind = robot.indices(poses)
    levels = [judge(d, o, 1, Limits())[0] for d, o in zip(ind.det_jd, ind.omega_min_deg)]
    return levels.index(Level.STOP)


def test_read_bag(bag: pathlib.Path) -> None:
    content = read_bag(bag)
    assert {t.name: t.count for t in content.topics}['/mocap/platform/pose'] == N_POSES
    stamps = [m.timestamp_ns for m in content.messages]
    assert stamps == sorted(stamps)
    only = read_bag(bag, ['/joint_states'])
    assert {t.name for t in only.topics} == {'/joint_states'}
    with pytest.raises(BagError, match='no topic'):
        read_bag(bag, ['/nope'])


def test_truncated_and_missing_bags_are_clear_errors(bag: pathlib.Path, tmp_path) -> None:
    with pytest.raises(BagError, match='does not exist'):
        read_bag(tmp_path / 'missing')
    mcap = next(bag.glob('*.mcap'))
    data = mcap.read_bytes()
    mcap.write_bytes(data[: len(data) // 2])
    with pytest.raises(BagError, match='cannot read bag'):
        read_bag(bag)
    (bag / 'metadata.yaml').write_text('not: [valid')
    with pytest.raises(BagError):
        read_bag(bag)


def test_remap_parsing() -> None:
    assert parse_remap('/a:=/b, /c:=/d') == {'/a': '/b', '/c': '/d'}
    assert parse_remap('') == {}
    with pytest.raises(ConfigError, match='FROM:=TO'):
        parse_remap('/a=/b')


def test_replay_through_monitor_in_one_process(bag: pathlib.Path, robot: Robot) -> None:
    """Real replay and monitor nodes on one Context: every pose yields one status."""
    run = replay_through_monitor(bag, monitor_params={**STALL_PROOF, **PATIENT})
    statuses = run.statuses
    sent = [m for _, m in run.sent if m.topic == '/mocap/platform/pose']
    assert len(sent) == N_POSES
    assert len(statuses) == N_POSES, f'{len(statuses)} statuses for {len(sent)} poses sent'
    # re-stamped to the present, spaced as recorded: the monitor judged them as live samples
    stamps = np.array([s.header.stamp.sec * 10**9 + s.header.stamp.nanosec for s in statuses])
    recorded = np.array([m.timestamp_ns for m in sent])
    assert np.max(np.abs(np.diff(stamps) - np.diff(recorded))) <= 1          # ns
    ages = [s.age for s in statuses]
    # never stamped after it was sent; seconds since 1970 as float64 resolve 0.24 us
    assert all(-1e-6 <= a < WAIT_S for a in ages), ages      # (its bound: how late it ran)
    poses = out_and_back(SAFE, UNSAFE, N_POSES)
    ind = robot.indices(poses)
    np.testing.assert_allclose([s.det_jd for s in statuses], ind.det_jd, rtol=1e-9)
    np.testing.assert_allclose([s.omega_deg for s in statuses], ind.omega_deg, rtol=1e-9)
    stops = [s.stop for s in statuses]
    first = expected_first_stop(robot, poses)
    assert 0 < first < N_POSES // 2
    assert_first_stop(statuses, first)
    assert all(stops[stops.index(True):]), 'the stop must stay latched after the values recover'


def test_replay_entry_point_errors(tmp_path: pathlib.Path) -> None:
    tool = installed_tool('replay')
    done = subprocess.run([str(tool), '--ros-args', '-p', f"bag:={tmp_path / 'none'}"],
                          capture_output=True, text=True, timeout=60, check=False)
    assert done.returncode == 1 and 'does not exist' in done.stderr
    assert 'Traceback' not in done.stderr
    done = subprocess.run([str(tool)], capture_output=True, text=True, timeout=60, check=False)
    assert done.returncode == 1 and "'bag' is required" in done.stderr


def test_two_processes_over_dds(ros_context, bag: pathlib.Path, robot: Robot) -> None:
    """Run replay process -> monitor process -> probe in this process, over DDS on loopback."""
    env = dict(os.environ)
    monitor = subprocess.Popen(
        [str(installed_tool('monitor')), '--ros-args', *ros_params(PATIENT),
         '-p', 'sensor_qos_reliable:=true',
         '-p', 'sensor_qos_depth:=1000'], env=env, stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT, text=True)
    probe = Probe(ros_context)
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(probe)
    replay = None
    try:
        assert spin_until(executor, lambda: bool(probe.stops) and probe.stops[0] is True,
                          WAIT_S), \
            'the monitor process did not publish its start-up stop'
        replay = subprocess.Popen(
            [str(installed_tool('replay')), '--ros-args', '-p', f'bag:={bag}',
             '-p', f'wait_for_subscribers_s:={WAIT_S}', '-p', 'restamp:=true'], env=env,
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT, text=True)
        assert spin_until(executor, lambda: len(probe.status) >= N_POSES, WAIT_S)
        assert replay.wait(timeout=WAIT_S) == 0
    finally:
        for proc in (replay, monitor):
            if proc is not None and proc.poll() is None:
                proc.terminate()
                proc.wait(timeout=10)
        executor.shutdown()
        probe.destroy_node()
    assert len(probe.status) == N_POSES
    poses = out_and_back(SAFE, UNSAFE, N_POSES)
    np.testing.assert_allclose([s.det_jd for s in probe.status], robot.indices(poses).det_jd,
                               rtol=1e-9)
    assert_first_stop(probe.status, expected_first_stop(robot, poses))


def test_shipped_bag_through_the_monitor(robot: Robot) -> None:
    """
    Run a shipped (SYNTHETIC) bag through the monitor, on the fake clock.

    A real ReplayNode re-stamps TT2 at 2x and a real MonitorNode, on its default input rules,
    takes every message at its due time (rosutil.replay_on_fake_clock: no scheduler, so the
    order and the timing are the recording's however busy this machine is). One status per
    pose, values of the core on the same pose, and the stop at the first pose whose values
    cross the limits, for the limits.
    """
    from pr_singularity_monitor.analysis.recording import load_recording
    from pr_singularity_monitor.sim.bags import JOINT_STATES_TOPIC, POSE_TOPIC

    bag = pathlib.Path(__file__).resolve().parent.parent / 'bags' / 'TT2'
    rec = load_recording(bag)
    statuses = replay_on_fake_clock(bag, rate=2.0, topics=(POSE_TOPIC, JOINT_STATES_TOPIC),
                                    monitor_params={'ik_residual_max_m': 0.05}).statuses
    assert len(statuses) == len(rec.t_pose)
    valid = [k for k, s in enumerate(statuses) if not (s.reason & 64)]      # after NO_DATA
    first_valid = valid[0]
    unjudged = [(k, s.reason_text) for k, s in enumerate(statuses[first_valid:], first_valid)
                if np.isnan(s.pose).any()]
    assert not unjudged, unjudged[:5]
    got = np.array([s.pose for s in statuses])
    np.testing.assert_allclose(got[first_valid:], rec.x_pose[first_valid:], atol=1e-12)
    ind = robot.indices(rec.x_pose)
    np.testing.assert_allclose([s.det_jd for s in statuses[first_valid:]],
                               ind.det_jd[first_valid:], rtol=1e-9)
    mode = int(np.sign(ind.det_jd[first_valid]))
    expected = next(k for k in range(first_valid, len(statuses))
                    if judge(ind.det_jd[k], ind.omega_min_deg[k], mode, Limits())[0] == Level.STOP)
    assert_first_stop(statuses[first_valid:], expected - first_valid)
    # in the recording's order (no scheduler): at that very pose, clear before it
    assert [s.stop for s in statuses[first_valid:]].index(True) == expected - first_valid
    assert all(s.stop for s in statuses[expected:]), 'the stop must stay latched'


def _collector(context, topics: dict) -> tuple:
    """Make a node recording every message of the given {topic: type}, reliable, deep QoS."""
    from rclpy.node import Node
    from rclpy.qos import QoSProfile, ReliabilityPolicy

    node = Node('collector', context=context)
    got: dict[str, list] = {topic: [] for topic in topics}
    qos = QoSProfile(depth=5000, reliability=ReliabilityPolicy.RELIABLE)
    for topic, msgtype in topics.items():
        node.create_subscription(msgtype, topic, got[topic].append, qos)
    return node, got


def test_replay_parameters_at_run_time(ros_context, bag: pathlib.Path) -> None:
    """rate, start_offset_s, remap and publish_clock of a real ReplayNode, seen by a subscriber."""
    import threading
    import time

    from geometry_msgs.msg import PoseStamped
    from rclpy.parameter import Parameter
    from rosgraph_msgs.msg import Clock as ClockMsg

    from pr_singularity_monitor.nodes.replay import ReplayNode

    collector, got = _collector(ros_context, {'/renamed/pose': PoseStamped, '/clock': ClockMsg})
    replay = ReplayNode(context=ros_context, parameter_overrides=[
        Parameter('bag', value=str(bag)), Parameter('rate', value=2.0),
        Parameter('start_offset_s', value=0.1), Parameter('topics', value='/mocap/platform/pose'),
        Parameter('remap', value='/mocap/platform/pose:=/renamed/pose'),
        Parameter('publish_clock', value=True), Parameter('wait_for_subscribers_s', value=WAIT_S)])
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(collector)
    executor.add_node(replay)
    try:
        content = read_bag(bag, ['/mocap/platform/pose']).messages
        t_first = content[0].timestamp_ns
        expected = [m for m in content if m.timestamp_ns >= t_first + 100_000_000]
        thread = threading.Thread(target=replay.play)
        start = time.monotonic()
        thread.start()
        while thread.is_alive():
            executor.spin_once(timeout_sec=0.01)
        elapsed = time.monotonic() - start - 0.3          # minus the discovery settle pause
        # (and the wait for the collector's match, at most WAIT_S)
        assert spin_until(executor, lambda: len(got['/renamed/pose']) >= len(expected)
                          and len(got['/clock']) >= len(expected), WAIT_S)
    finally:
        executor.shutdown()
        replay.destroy_node()
        collector.destroy_node()
    stamps = [m.header.stamp.sec * 10**9 + m.header.stamp.nanosec for m in got['/renamed/pose']]
    assert stamps == [m.timestamp_ns for m in expected]            # offset, order, no restamp
    clock = [c.clock.sec * 10**9 + c.clock.nanosec for c in got['/clock']]
    assert clock == [m.timestamp_ns for m in expected]
    span = (expected[-1].timestamp_ns - expected[0].timestamp_ns) * 1e-9
    # never early: the rate holds the pass back to span / rate; later by how late this machine
    # ran the thread (idle: < 0.1 s), bounded only so that a hang fails
    assert span / 2 - 0.02 <= elapsed <= span / 2 + 2 * WAIT_S, (elapsed, span)


def test_a_looped_replay_with_sim_time_stops_the_monitor_at_the_loop(
        robot: Robot, tmp_path: pathlib.Path) -> None:
    """
    Stop the monitor at the loop of a looped replay with sim time.

    loop + publish_clock into a monitor on use_sim_time: at the loop the recording's
    stamps (and /clock) go back to the start, which the monitor must not take as new data.
    On the fake clock (rosutil.replay_on_fake_clock: two passes, /clock before each sample as
    the replay sends it, the monitor's node clock that /clock): over DDS a monitor that falls
    behind can judge the end of the first pass after /clock has already gone back (samples
    then far in the future), which is this machine's scheduling, not the loop rule.
    """
    safe_b = np.array([0.05, 0.7, 0.0, 0.0])
    n = 41
    loop_bag = trajectory_bag(tmp_path / 'loop', robot, out_and_back(SAFE, safe_b, n))
    statuses = replay_on_fake_clock(loop_bag, restamp=False, publish_clock=True, passes=2,
                                    monitor_params={'use_sim_time': True, **PATIENT}).statuses
    assert len(statuses) == 2 * n                                   # one per pose, each pass
    first_pass = statuses[:n]
    assert not first_pass[-1].stop, [s.reason_text for s in first_pass]  # safe all the way
    assert all(s.stop for s in statuses[n:])                        # from the loop on
    assert statuses[n].reason & Reason.BAD_INPUT and 'backwards' in statuses[n].reason_text


def test_restamped_messages_are_never_stamped_after_they_are_sent(
        ros_context, bag: pathlib.Path) -> None:
    """
    Never stamp a restamped message after it is sent.

    restamp: each header.stamp <= the wall time at which it was published, even when the
    replay thread is held up (here: a clock read taking 50 ms) while the pass starts.
    """
    import time

    from rclpy.parameter import Parameter

    from pr_singularity_monitor.nodes.replay import ReplayNode

    replay = ReplayNode(context=ros_context, parameter_overrides=[
        Parameter('bag', value=str(bag)), Parameter('restamp', value=True),
        Parameter('rate', value=4.0), Parameter('wait_for_subscribers_s', value=0.0)])
    real_clock = replay.get_clock()

    class SlowClock:
        def now(self):
            time.sleep(0.05)
            return real_clock.now()

    replay.get_clock = lambda: SlowClock()
    sent: list[tuple[int, int]] = []
    for topic, pub in replay.publishers_by_topic.items():
        def publish(msg, _topic=topic) -> None:
            if hasattr(msg, 'header'):
                sent.append((msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec,
                             time.time_ns()))
        pub.publish = publish
    try:
        replay.play()
    finally:
        replay.get_clock = lambda: real_clock
        replay.destroy_node()
    assert len(sent) == len(read_bag(bag).messages)
    ahead = [stamp - sent_ns for stamp, sent_ns in sent if stamp > sent_ns]
    assert not ahead, f'{len(ahead)} stamps ahead of their send time, up to {max(ahead)} ns'
