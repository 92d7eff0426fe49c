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

"""The monitor node in a real SingleThreadedExecutor with a probe node (own Context per test)."""

from __future__ import annotations

import math
import time

import numpy as np
from pr_singularity_monitor.errors import ConfigError
from pr_singularity_monitor.kinematics import Robot
from pr_singularity_monitor.monitoring.decision import Reason
from pr_singularity_monitor.nodes.monitor import MonitorNode, RESET_SERVICE
from pr_singularity_monitor_msgs.msg import SingularityStatus
import pytest
from rclpy.executors import SingleThreadedExecutor
from rosutil import JUMPY, overrides, Probe, spin_for, spin_until, STALL_PROOF, WAIT_S
from std_srvs.srv import Trigger

SAFE = np.array([0.1, 0.7, 0.0, 0.0])                                       # det 0.021, O34 2.67
UNSAFE = np.array([0.087, 0.705, math.radians(-3.93), math.radians(3.38)])  # VT2 end: det 0.014
RELAXED = {**STALL_PROOF, **JUMPY}


@pytest.fixture()
def graph(ros_context):
    """(executor, monitor, probe) on one executor; the monitor with relaxed timeouts."""
    def build(params: dict | None = None):
        monitor = MonitorNode(context=ros_context,
                              parameter_overrides=overrides({**RELAXED, **(params or {})}))
        probe = Probe(ros_context)
        executor = SingleThreadedExecutor(context=ros_context)
        executor.add_node(monitor)
        executor.add_node(probe)
        assert spin_until(executor, lambda: probe.pose_pub.get_subscription_count() > 0
                          and probe.joint_pub.get_subscription_count() > 0, WAIT_S)
        built.append((executor, monitor, probe))
        return executor, monitor, probe
    built: list = []
    yield build
    for executor, monitor, probe in built:
        executor.shutdown()
        monitor.destroy_node()
        probe.destroy_node()


def send(executor, monitor: MonitorNode, probe: Probe, robot: Robot, x: np.ndarray,
         q: np.ndarray | None = None, **kwargs) -> SingularityStatus:
    """One joint state (waited for at the monitor) + pose, stamped now; wait for its status."""
    n = len(probe.status)
    joints = monitor.core.joints.received
    stamp = time.time_ns()
    probe.send_joints(robot.inverse(x)[0] if q is None else q, stamp)
    assert spin_until(executor, lambda: monitor.core.joints.received > joints, WAIT_S)
    probe.send_pose(x, stamp, **kwargs)
    assert spin_until(executor, lambda: len(probe.status) > n, WAIT_S), 'no status for the pose'
    return probe.status[-1]


def call_reset(executor, probe: Probe) -> Trigger.Response:
    client = probe.create_client(Trigger, RESET_SERVICE)
    assert client.wait_for_service(timeout_sec=WAIT_S)
    future = client.call_async(Trigger.Request())
    executor.spin_until_future_complete(future, timeout_sec=WAIT_S)
    assert future.done()
    return future.result()


def test_stop_is_asserted_until_data_and_latched_for_late_joiners(graph, robot: Robot) -> None:
    executor, monitor, probe = graph()
    assert spin_until(executor, lambda: bool(probe.stops), WAIT_S)
    assert probe.stops[0] is True
    status = send(executor, monitor, probe, robot, SAFE)
    assert status.stop is False and status.level == SingularityStatus.LEVEL_OK
    assert spin_until(executor, lambda: probe.last_stop() is False, WAIT_S)


def test_status_values_equal_the_core(graph, robot: Robot) -> None:
    executor, monitor, probe = graph()
    status = send(executor, monitor, probe, robot, SAFE)
    ind = robot.indices(SAFE)
    assert status.det_jd == pytest.approx(ind.det_jd[0], rel=1e-9)
    np.testing.assert_allclose(status.omega_deg, ind.omega_deg[0], rtol=1e-9)
    assert list(status.dominant_pair) == [3, 4]
    np.testing.assert_allclose(status.pose, SAFE, atol=1e-12)
    np.testing.assert_allclose(status.q, ind.q[0], atol=1e-12)
    assert status.ik_residual < 1e-9
    assert status.header.frame_id == 'base_link'
    sent = probe.sent_stamps[-1]
    assert status.header.stamp.sec * 1_000_000_000 + status.header.stamp.nanosec == sent
    assert 0.0 <= status.age < RELAXED['pose_timeout_s']           # a value, not timing
    assert status.source == SingularityStatus.SOURCE_MOCAP
    np.testing.assert_allclose(status.encoder_pose, SAFE, atol=1e-9)
    assert status.limits.det_jd_limit == 0.015 and status.limits.assembly_mode_sign == 1


def send_for(executor, monitor, probe, robot: Robot, x: np.ndarray,
             seconds: float) -> SingularityStatus:
    """Pairs of x, back to back, for `seconds` (a reset needs reset_window_s of clean input)."""
    end = time.monotonic() + seconds
    status = send(executor, monitor, probe, robot, x)
    while time.monotonic() < end:
        status = send(executor, monitor, probe, robot, x)
    return status


def test_latch_and_reset(graph, robot: Robot) -> None:
    # the reset window is read on the monitor's steady clock, injected here: it moves only
    # when the test moves it, so no stall of this process can let the early reset through or
    # make the window pass (the same on the fake clock, test_failsafe_sequences.py)
    executor, monitor, probe = graph({'reset_window_s': 1.0})
    steady = [time.monotonic()]
    monitor._steady_now = lambda: steady[0]
    assert not send(executor, monitor, probe, robot, SAFE).stop
    bad = send(executor, monitor, probe, robot, UNSAFE)
    assert (bad.stop and bad.reason & Reason.DET_BELOW_LIMIT
            and bad.reason & Reason.OMEGA_BELOW_LIMIT)
    assert not call_reset(executor, probe).success            # values still unsafe
    back = send(executor, monitor, probe, robot, SAFE)
    # (PREDICTED may be set too: the last 0.1 s of r jumped down and back, a steep slope)
    # latched after recovery
    assert back.stop and back.reason & ~Reason.PREDICTED == Reason.LATCHED
    assert 'latched: DET_BELOW_LIMIT|OMEGA_BELOW_LIMIT' in back.reason_text
    response = call_reset(executor, probe)                      # safe, but not for 1 s yet
    assert not response.success and '1.0 s' in response.message
    for _ in range(11):             # 1.1 s of clean pairs, each judged, on the steady clock
        steady[0] += 0.1
        send(executor, monitor, probe, robot, SAFE)
    response = call_reset(executor, probe)
    assert response.success, response.message
    assert spin_until(executor, lambda: probe.last_stop() is False, WAIT_S)
    assert not send(executor, monitor, probe, robot, SAFE).stop


def test_reset_is_refused_on_stale_input(graph, robot: Robot) -> None:
    executor, monitor, probe = graph({'pose_timeout_s': 0.2, 'joint_state_timeout_s': 0.2})
    send_for(executor, monitor, probe, robot, SAFE, 0.3)
    send(executor, monitor, probe, robot, UNSAFE)
    send_for(executor, monitor, probe, robot, SAFE, 0.3)
    spin_for(executor, 0.4)                                      # both inputs go silent
    response = call_reset(executor, probe)
    assert not response.success and 'fresh' in response.message
    assert probe.last_stop() is True


@pytest.mark.parametrize(('kwargs', 'reason'), [
    ({'quat': (0.0, 0.0, 0.0, 0.0)}, Reason.BAD_INPUT),
    ({'quat': (math.nan, 0.0, 0.0, 1.0)}, Reason.BAD_INPUT),
    ({'y': 0.05}, Reason.BAD_INPUT),
    ({'quat': (math.sin(0.05), 0.0, 0.0, math.cos(0.05))}, Reason.BAD_INPUT),
])
def test_bad_pose_stops_and_the_node_lives_on(graph, robot: Robot, kwargs, reason) -> None:
    executor, monitor, probe = graph()
    assert not send(executor, monitor, probe, robot, SAFE).stop
    status = send(executor, monitor, probe, robot, SAFE, **kwargs)
    assert status.stop and status.reason & reason
    assert status.reason_text
    assert send(executor, monitor, probe, robot, SAFE).stop           # latched, node still serving
    assert monitor.core.pose.received == 3


def test_ik_mismatch_stops(graph, robot: Robot) -> None:
    executor, monitor, probe = graph()
    assert not send(executor, monitor, probe, robot, SAFE).stop
    status = send(executor, monitor, probe, robot, SAFE,
                  q=robot.inverse(SAFE)[0] + [0.0, 0.02, 0.0, 0.0])
    assert status.stop and status.reason & Reason.IK_MISMATCH
    assert status.ik_residual == pytest.approx(0.02, abs=1e-9)


def test_pose_without_joint_states_is_not_safe(graph) -> None:
    executor, monitor, probe = graph()
    probe.send_pose(SAFE, time.time_ns())
    assert spin_until(executor, lambda: bool(probe.status), WAIT_S)
    assert probe.status[-1].stop and probe.status[-1].reason & Reason.NO_DATA


def test_stale_joint_states_raise_the_stop(graph, robot: Robot) -> None:
    executor, monitor, probe = graph({'joint_state_timeout_s': 0.1, 'pose_timeout_s': 5.0})
    assert not send(executor, monitor, probe, robot, SAFE).stop
    last_joint = time.monotonic()
    assert spin_until(executor, lambda: False in probe.stops, WAIT_S)
    assert spin_until(executor, lambda: probe.last_stop() is True, WAIT_S)
    # timeout + watchdog period + how late this process ran (idle: ~0.12 s; the exact
    # latency on the fake clock: test_failsafe_sequences.py)
    print(f'stop {time.monotonic() - last_joint:.3f} s after the last joint state')
    assert monitor.core.latch.latched == Reason.STALE_INPUT
    assert any(item.startswith('joint state silent') for item in monitor.core.stale)


def test_bad_configuration_is_refused(ros_context) -> None:
    with pytest.raises(ConfigError, match='det_jd_limit'):
        MonitorNode(context=ros_context, parameter_overrides=overrides({'det_jd_limit': -1.0}))
    with pytest.raises(ConfigError, match='joint_names'):
        MonitorNode(context=ros_context,
                    parameter_overrides=overrides({'joint_names': ['a', 'a', 'b', 'c']}))
    with pytest.raises(ConfigError, match='geometry'):
        MonitorNode(context=ros_context,
                    parameter_overrides=overrides({'geometry_file': '/nonexistent.yaml'}))


def test_assembly_change_with_the_same_q_stops(graph, robot: Robot) -> None:
    """
    Stop with ASSEMBLY_MODE on an assembly change with the same q.

    The platform jumps to another real solution of the same q (as under an external push at
    an AC point): ASSEMBLY_MODE, even though IK of the new pose matches the encoders.
    """
    executor, monitor, probe = graph()
    assert not send(executor, monitor, probe, robot, SAFE).stop
    q = robot.inverse(SAFE)[0]
    sol = robot.forward(q)
    others = [p for p in sol.poses if p[1] > 0 and np.max(np.abs(p - SAFE)) > 0.05]
    other = min(others, key=lambda p: np.max(np.abs(p[2:])))
    status = send(executor, monitor, probe, robot, other, q=q)
    assert status.stop and status.reason & Reason.ASSEMBLY_MODE
    assert status.ik_residual < 1e-6                      # the encoders cannot tell
    assert 'assembly branch' in status.reason_text


def test_branch_tracking_follows_a_smooth_trajectory(graph, robot: Robot) -> None:
    executor, monitor, probe = graph()
    path = SAFE + np.linspace(0, 1, 30)[:, None] * (np.array([0.0, 0.72, 0.1, 0.1]) - SAFE)
    for k, x in enumerate(path):
        status = send(executor, monitor, probe, robot, x)
        assert not status.reason & Reason.ASSEMBLY_MODE, status.reason_text


def test_the_shipped_parameter_file_lists_every_parameter(ros_context_factory) -> None:
    """
    Check that the shipped parameter file lists every parameter.

    config/monitor.yaml (installed to share/) documents each declared parameter, with the
    declared default, and the node starts from it.
    """
    import pathlib

    import yaml
    from ament_index_python.packages import get_package_share_directory
    from rclpy.parameter import Parameter

    from pr_singularity_monitor.nodes.monitor import PARAMETERS

    path = pathlib.Path(get_package_share_directory('pr_singularity_monitor')) / 'config' / \
        'monitor.yaml'
    values = yaml.safe_load(path.read_text())['/**']['ros__parameters']
    assert set(values) == {spec.name for spec in PARAMETERS}
    for spec in PARAMETERS:
        # a parameter declared by type only (no default) is written as an empty list
        default = [] if isinstance(spec.default, Parameter.Type) else spec.default
        assert values[spec.name] == default, spec.name
    node = MonitorNode(context=ros_context_factory(['--ros-args', '--params-file', str(path)]))
    try:
        assert node.core.config.pose_source == 'both'
    finally:
        node.destroy_node()
