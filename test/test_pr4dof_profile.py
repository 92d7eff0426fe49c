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
The monitor's pr4dof profile: the builders' topics and types in and out.

Node-level sequences on a fake clock (the same rules as the ros profile: NaN, frozen, late,
restart after a latched stop), the outputs against an independent derivation of the OTS, and
the profile end to end over DDS: a publisher in the builders' types and QoS in this process,
the monitor in its own.
"""

from __future__ import annotations

import functools
import math
import subprocess

import numpy as np
from pr_msgs.msg import PRArrayH, PRBoolH, PRFloatH, PRMocap, PROTS
from pr_singularity_monitor.bench.benchmarks import stop_process
from pr_singularity_monitor.kinematics import Robot
from pr_singularity_monitor.monitoring.decision import Reason
from pr_singularity_monitor.nodes.qos import RCLCPP_DEFAULT_QOS
import pytest
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rosutil import array_h, DrivenMonitor, spin_for, spin_until, WAIT_S
from test_cli_indices import installed_tool
from test_nodes_processes import PATIENT_ARGS

SAFE = np.array([0.1, 0.7, 0.0, 0.0])
SAFE_B = np.array([0.05, 0.68, math.radians(4.0), math.radians(-6.0)])
UNSAFE = np.array([0.087, 0.705, math.radians(-3.93), math.radians(3.38)])
DT = 0.01                      # the builders' controller period


def jitter(x, k: int) -> np.ndarray:
    """
    Return x plus 0.1 um steps (k mod 5 of them, on its first coordinate).

    A real mocap pose never repeats exactly (0.5 mm camera noise).
    """
    return np.asarray(x) + np.array([1e-7 * (k % 5), 0.0, 0.0, 0.0])


class Pr4dofDriven(DrivenMonitor):
    """DrivenMonitor with the pr4dof profile; records PROTS, PRFloatH and PRBoolH outputs."""

    def __init__(self, context, params) -> None:
        super().__init__(context, {'input_profile': 'pr4dof', **params})
        io = self.node.pr4dof
        self.ots: list[tuple] = []
        self.dets: list[tuple] = []
        self.pr_stops: list[bool] = []
        io.ots_pub.publish = lambda m: self.ots.append(
            (list(m.ots_ang), list(m.ots.data), m.ots.rows, m.ots.cols, m.header.frame_id,
             m.header.stamp.sec + m.header.stamp.nanosec * 1e-9))
        io.det_pub.publish = lambda m: self.dets.append(
            (m.data, m.header.stamp.sec + m.header.stamp.nanosec * 1e-9))
        io.stop_pub.publish = lambda m: self.pr_stops.append(m.data)
        self.iteration = 0

    def pr_pair(self, robot: Robot, x, pose_stamp: float | None = None, pose=None) -> None:
        """
        Send one joint_position and one x_mocap_sync sample.

        The builders' synchroniser stamps the pose with its joint sample's stamp and puts an
        iteration counter in frame_id.
        """
        self.iteration += 1
        stamp = self.node_now
        self.node.pr4dof.on_joint_position(array_h(robot.inverse(np.asarray(x))[0], stamp,
                                                   str(self.iteration)))
        self.node.pr4dof.on_sync_pose(array_h(jitter(x, self.iteration) if pose is None else pose,
                                              stamp if pose_stamp is None else pose_stamp,
                                              str(self.iteration)))
        self.advance(DT)


@pytest.fixture()
def pr4dof(driven):
    """Conftest's driven monitors, speaking the builders' topics."""
    return functools.partial(driven, cls=Pr4dofDriven)


def clean(m: Pr4dofDriven, robot: Robot, x=SAFE, seconds: float = 0.3) -> None:
    for _ in range(int(seconds / DT) + 1):
        m.pr_pair(robot, x)


# --- an independent oracle of the OTS -------------------------------------------------------

def numeric_jacobian(robot: Robot, x: np.ndarray, h: float = 1e-6) -> np.ndarray:
    """dq/dX by central differences of the inverse kinematics (no closed form reused)."""
    return np.column_stack([(robot.inverse(x + h * e)[0] - robot.inverse(x - h * e)[0]) / (2 * h)
                            for e in np.eye(4)])


def numeric_det(robot: Robot, x: np.ndarray) -> float:
    """Compute what the builders' for_jac node publishes: det(dq/dX)."""
    return float(np.linalg.det(numeric_jacobian(robot, x)))


def numeric_ots(robot: Robot, x: np.ndarray) -> np.ndarray:
    """6 x 4: column i = the twist (w; v_Om) of extending actuator i alone, |w| = 1."""
    jac = numeric_jacobian(robot, x)
    theta = x[2]
    out = np.empty((6, 4))
    for i in range(4):
        xd, zd, thd, psd = np.linalg.solve(jac, np.eye(4)[i])
        w = np.array([math.sin(theta) * psd, thd, math.cos(theta) * psd])   # eq. (19)
        n = np.linalg.norm(w)
        out[:, i] = [*(w / n), xd / n, 0.0, zd / n]
    return out


@pytest.mark.parametrize('x', [SAFE, SAFE_B])
def test_outputs_in_the_builders_layout(pr4dof, robot: Robot, x) -> None:
    m = pr4dof()
    clean(m, robot, x)
    assert m.status and not m.status[-1].stop
    ang, data, rows, cols, frame_id, stamp = m.ots[-1]
    status = m.status[-1]
    assert (rows, cols) == (6, 4) and len(data) == 24
    np.testing.assert_allclose(ang, status.omega_deg, atol=1e-12)
    ots = np.array(data).reshape(6, 4)                 # row-major, one OTS per column
    np.testing.assert_allclose(ots, numeric_ots(robot, x), atol=2e-5)
    # the six angles from those columns, in the order 12 13 14 23 24 34, folded to [0, 90]
    pairs = [(0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3)]
    folded = [math.degrees(math.acos(min(1.0, abs(ots[:3, i] @ ots[:3, j])))) for i, j in pairs]
    np.testing.assert_allclose(ang, folded, atol=1e-5)
    det, det_stamp = m.dets[-1]
    assert det == pytest.approx(numeric_det(robot, x), rel=1e-6)
    assert det == status.det_jd
    assert frame_id == str(m.iteration)                 # the input's frame_id is passed on
    assert stamp == pytest.approx(status.header.stamp.sec + status.header.stamp.nanosec * 1e-9)
    assert m.pr_stops[-1] is False


def test_frame_id_is_ignored_even_with_mocap_frame_id_set(pr4dof, robot: Robot) -> None:
    m = pr4dof(mocap_frame_id='mocap')                 # a ros-profile setting; pr4dof ignores it
    clean(m, robot)
    assert not m.stop


@pytest.mark.parametrize('bad', ['nan', 'old', 'future', 'repeated_stamp'])
def test_bad_pose_stops_and_sends_no_numbers(pr4dof, robot: Robot, bad: str) -> None:
    m = pr4dof()
    clean(m, robot)
    assert not m.stop
    n_ots = len(m.ots)
    frozen_stamp = m.node_now - DT
    for _ in range(30):
        if bad == 'nan':
            m.pr_pair(robot, SAFE, pose=[0.1, math.nan, 0.0, 0.0])
        elif bad == 'old':
            m.pr_pair(robot, SAFE, pose_stamp=m.node_now - 0.5)
        elif bad == 'future':
            m.pr_pair(robot, SAFE, pose_stamp=m.node_now + 5.0)
        else:
            m.pr_pair(robot, SAFE, pose_stamp=frozen_stamp)
        assert m.stop and m.pr_stops[-1] is True
        assert m.status[-1].stop
    assert len(m.ots) == n_ots          # no PROTS (nor PRFloatH) for a rejected sample
    assert m.reset().success is False


def test_frozen_synchroniser_stops_and_blocks_a_reset(pr4dof, robot: Robot) -> None:
    """
    Check that exactly repeated poses beyond max_repeated_poses stop and block a reset.

    x_mocap_sync re-publishes the last mocap pose under fresh stamps when the cameras drop
    out: exactly repeated values beyond max_repeated_poses stop, and a reset is refused while
    they go on; once the pose moves again, a reset after the window clears the stop.
    """
    m = pr4dof(max_repeated_poses=5)
    path = [SAFE + np.array([1e-4 * k, 0, 0, 0]) for k in range(40)]
    for x in path:
        m.pr_pair(robot, x)
    assert not m.stop
    frozen = path[-1]
    for k in range(40):                 # the robot moves on, the pose does not
        m.pr_pair(robot, path[-1] + np.array([1e-5 * k, 0, 0, 0]), pose=frozen)
        if k >= 5:
            assert m.stop
            assert m.status[-1].reason & Reason.STALE_INPUT
    assert 'repeated' in m.status[-1].reason_text
    assert m.reset().success is False
    for k in range(40):
        m.pr_pair(robot, path[-1] + np.array([1e-5 * (40 + k), 0, 0, 0]))
    assert m.reset().success and not m.stop


def test_restart_keeps_a_latched_stop(pr4dof, robot: Robot) -> None:
    first = pr4dof()
    clean(first, robot)
    for _ in range(5):
        first.pr_pair(robot, UNSAFE)
    assert first.stop
    first.destroy()                     # the restart: its lock goes with it
    second = pr4dof()                   # same state file
    second.node.publish_stop()          # as its republish timer does
    assert second.stop and second.pr_stops[-1] is True
    clean(second, robot, seconds=0.5)
    assert all(s.stop for s in second.status)
    assert second.status[-1].reason & Reason.LATCHED
    assert second.reset().success and not second.stop


def test_silent_joint_position_stops(pr4dof, robot: Robot) -> None:
    m = pr4dof()
    clean(m, robot)
    m.advance(0.2)                       # nothing for 0.2 s: both streams silent
    assert m.stop and m.pr_stops[-1] is True


def test_prmocap_input_uses_current_time_when_the_header_is_unset(pr4dof, robot: Robot) -> None:
    """
    Check that current_time is the sample's time; with no time at all it is rejected.

    The builders' mocap node fills current_time only.
    """
    m = pr4dof(pr4dof_pose_input='mocap')
    io = m.node.pr4dof

    def mocap(x, current_s: float | None) -> PRMocap:
        msg = PRMocap()
        if current_s is not None:
            ns = int(round(current_s * 1e9))
            msg.current_time.sec, msg.current_time.nanosec = divmod(ns, 1_000_000_000)
        msg.x_coord.data = [float(v) for v in x]
        return msg

    for _ in range(30):
        io.on_joint_position(array_h(robot.inverse(SAFE)[0], m.node_now))
        io.on_mocap_pose(mocap(SAFE, m.node_now))
        m.advance(DT)
    assert not m.stop and m.ots
    for _ in range(5):
        io.on_joint_position(array_h(robot.inverse(SAFE)[0], m.node_now))
        io.on_mocap_pose(mocap(SAFE, None))
        m.advance(DT)
    assert m.stop and m.status[-1].reason & Reason.BAD_INPUT


def test_unknown_profile_is_refused(ros_context, tmp_path) -> None:
    from pr_singularity_monitor.errors import ConfigError
    with pytest.raises(ConfigError, match='input_profile'):
        DrivenMonitor(ros_context, {'input_profile': 'lab', 'state_file': str(tmp_path / 's')})
    with pytest.raises(ConfigError, match='pr4dof_pose_input'):
        DrivenMonitor(ros_context, {'input_profile': 'pr4dof', 'pr4dof_pose_input': 'raw',
                                    'state_file': str(tmp_path / 's')})


# --- end to end over DDS ----------------------------------------------------------------------

class LabSide(Node):
    """
    The builders' side: their synchroniser's and encoders' topics, and their evader.

    The topics are in their QoS; the evader subscribes to ang_ots_med, for_jac_det_med and
    our PRBoolH stop.
    """

    def __init__(self, context) -> None:
        super().__init__('lab_side', context=context)
        self.pose_pub = self.create_publisher(PRArrayH, 'x_mocap_sync', RCLCPP_DEFAULT_QOS)
        self.joint_pub = self.create_publisher(PRArrayH, 'joint_position', RCLCPP_DEFAULT_QOS)
        self.ots: list[PROTS] = []
        self.dets: list[PRFloatH] = []
        self.stops: list[bool] = []
        self.create_subscription(PROTS, 'ang_ots_med', self.ots.append, RCLCPP_DEFAULT_QOS)
        self.create_subscription(PRFloatH, 'for_jac_det_med', self.dets.append,
                                 RCLCPP_DEFAULT_QOS)
        self.create_subscription(PRBoolH, 'singularity_stop', lambda m: self.stops.append(m.data),
                                 RCLCPP_DEFAULT_QOS)

    def send(self, robot: Robot, x, k: int) -> None:
        import time
        stamp = time.time()
        self.joint_pub.publish(array_h(robot.inverse(np.asarray(x))[0], stamp, str(k)))
        self.pose_pub.publish(array_h(x, stamp, str(k)))


def test_pr4dof_profile_end_to_end_over_dds(ros_context, robot: Robot, tmp_path) -> None:
    lab = LabSide(ros_context)
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(lab)
    monitor = subprocess.Popen(
        [str(installed_tool('monitor')), '--ros-args', *PATIENT_ARGS,
         '-p', 'input_profile:=pr4dof',
         '-p', f"state_file:={tmp_path / 'state.json'}"],
        stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        assert spin_until(executor, lambda: lab.pose_pub.get_subscription_count() > 0
                          and lab.count_publishers('ang_ots_med') > 0, WAIT_S)
        k = 0

        def run(x, seconds: float, until=None) -> None:
            nonlocal k
            import time
            end = time.monotonic() + seconds
            while time.monotonic() < end and not (until and until()):
                k += 1
                lab.send(robot, jitter(x, k), k)
                spin_for(executor, DT)

        def cleared() -> bool:
            # every output seen (they are separate topics: one can arrive before another)
            return bool(lab.stops) and lab.stops[-1] is False and bool(lab.ots) and bool(lab.dets)

        run(SAFE, WAIT_S, until=cleared)      # PATIENT_ARGS: no stall latches a stale stop
        assert cleared(), 'the start-up stop did not clear'
        ots = lab.ots[-1]
        np.testing.assert_allclose(np.array(ots.ots.data).reshape(ots.ots.rows, ots.ots.cols),
                                   numeric_ots(robot, SAFE), atol=2e-5)
        assert int(ots.header.frame_id) <= k                  # the iteration counter passed on
        assert ots.current_time.sec + ots.current_time.nanosec * 1e-9 >= \
            ots.init_time.sec + ots.init_time.nanosec * 1e-9
        assert lab.dets[-1].data == pytest.approx(numeric_det(robot, SAFE), rel=1e-4)  # jitter
        run(UNSAFE, WAIT_S, until=lambda: lab.stops[-1] is True and lab.dets[-1].data < 0.015)
        assert lab.stops[-1] is True
        assert lab.dets[-1].data < 0.015
        run(SAFE, 0.5)
        assert lab.stops[-1] is True                          # latched
    finally:
        stop_process(monitor)
        executor.shutdown()
        lab.destroy_node()
