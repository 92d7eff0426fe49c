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
Input sequences through the monitor node's own callbacks on a fake clock.

The four sequences an outside review found reading "safe", and the rules of
docs/fail-safety.md around them.
"""

from __future__ import annotations

import json
import math

import numpy as np
from pr_singularity_monitor.kinematics import Robot
from pr_singularity_monitor.monitoring.decision import Reason
from pr_singularity_monitor_msgs.msg import SingularityStatus
import pytest
from rosutil import DrivenMonitor, pose_msg

SAFE = np.array([0.1, 0.7, 0.0, 0.0])                                        # det 0.021
SAFE_B = np.array([0.0, 0.7, 0.0, 0.0])                                      # det 0.027
UNSAFE = np.array([0.087, 0.705, math.radians(-3.93), math.radians(3.38)])   # VT2 end: det 0.014
DT = 0.008                                                                   # 125 Hz


def pair(m: DrivenMonitor, robot: Robot, x: np.ndarray, *, pose_stamp: float | None = None,
         dt: float = DT) -> None:
    """One joint state and one pose of pose x at the current time, then dt passes."""
    m.joints(robot.inverse(x)[0])
    m.pose(x, pose_stamp)
    m.advance(dt)


def clean_run(m: DrivenMonitor, robot: Robot, x: np.ndarray = SAFE, seconds: float = 0.3) -> None:
    for _ in range(int(seconds / DT) + 1):
        pair(m, robot, x)


# --- the four sequences of the review ---------------------------------------------------------

@pytest.mark.parametrize('source', ['both', 'mocap'])
def test_steadily_late_mocap_never_reads_safe(driven, robot: Robot, source: str) -> None:
    """Joint states live, every pose 0.5 s late with monotone stamps, moving to VT2's end."""
    m = driven(pose_source=source)
    path = [SAFE + (UNSAFE - SAFE) * k / 60 for k in range(61)]
    for x in path:
        m.joints(robot.inverse(x)[0])
        m.pose(x, m.t - 0.5)
        m.advance(DT)
    assert m.status and all(s.stop for s in m.status)
    assert all(s.reason & Reason.STALE_INPUT for s in m.status)
    assert all(m.stops)
    assert '0.5' in m.status[-1].reason_text


def test_late_mocap_is_caught_by_the_lag_check_without_clock_sync(driven, robot: Robot) -> None:
    """max_sample_age_s 0 (unsynchronised hosts) keeps the pose-vs-joint-state lag check."""
    m = driven(max_sample_age_s=0.0)
    for _ in range(40):
        m.joints(robot.inverse(SAFE)[0])
        m.pose(SAFE, m.t - 0.5)
        m.advance(DT)
    assert all(s.stop and s.reason & Reason.STALE_INPUT for s in m.status)
    text = m.status[-1].reason_text
    assert 'lags the newest joint state' in text or 'joint-state stamps' in text


@pytest.mark.parametrize('bad', ['nan', 'frozen', 'backwards', 'skewed', 'old', 'future'])
def test_reset_is_refused_while_poses_are_rejected(driven, robot: Robot, bad: str) -> None:
    m = driven()
    clean_run(m, robot)
    assert not m.stop
    pair(m, robot, UNSAFE)                       # a real stop to reset from
    assert m.stop
    stopped_at = len(m.status)
    last = m.t - DT
    for k in range(30):
        m.joints(robot.inverse(SAFE)[0])
        if bad == 'nan':
            m.pose(SAFE, quat=(math.nan, 0.0, 0.0, 1.0))
        elif bad == 'frozen':
            m.pose(SAFE, last)
        elif bad == 'backwards':
            m.pose(SAFE, last - 1.0 - k * DT)    # a stream that keeps running behind
        elif bad == 'skewed':
            m.pose(SAFE, m.t - 0.07)
        elif bad == 'old':
            m.pose(SAFE, m.t - 0.3)
        else:
            m.pose(SAFE, m.t + 0.5)
        m.advance(DT)
        response = m.reset()
        assert not response.success, response.message
        assert m.stop and m.stops[-1] is True
    assert all(s.stop for s in m.status[stopped_at - 1:])


def test_restart_keeps_a_latched_stop_until_reset(driven, robot: Robot, tmp_path) -> None:
    first = driven()
    clean_run(first, robot)
    pair(first, robot, UNSAFE)
    assert first.stop
    state = json.loads((tmp_path / 'state.json').read_text())
    assert state['stopped'] is True and state['latched_reason'] & Reason.DET_BELOW_LIMIT
    first.destroy()

    second = driven()
    assert second.stop
    second.advance(DT)
    clean_run(second, robot, seconds=0.5)
    assert second.stop and all(s.stop for s in second.status)
    last = second.status[-1]
    assert last.reason & Reason.LATCHED and last.latched_reason & Reason.DET_BELOW_LIMIT
    assert 'previous' in last.reason_text or 'before this start' in last.reason_text
    response = second.reset()
    assert response.success, response.message
    assert not second.stop and second.stops[-1] is False
    assert json.loads((tmp_path / 'state.json').read_text())['stopped'] is False


@pytest.mark.parametrize('content', ['{not json', '{"format": "other"}', ''])
def test_a_corrupt_state_file_counts_as_latched(driven, robot: Robot, tmp_path, content) -> None:
    (tmp_path / 'state.json').write_text(content)
    m = driven()
    clean_run(m, robot)
    assert m.stop and 'unreadable' in m.status[-1].reason_text
    assert m.reset().success and not m.stop


def test_a_missing_state_file_is_a_clean_start(driven, robot: Robot) -> None:
    m = driven()
    assert m.stop
    clean_run(m, robot, seconds=0.05)
    assert not m.stop


def test_a_backlog_judged_late_is_rejected_for_age(driven, robot: Robot) -> None:
    """
    Reject for age a backlog of samples judged late.

    Samples queued while the node was busy: their stamps are older than max_sample_age_s
    when their callbacks finally run, although they arrive back to back now.
    """
    m = driven()
    clean_run(m, robot)
    assert not m.stop
    start = m.t
    m.t = start + 0.15
    for k in range(50):                          # 50 pairs stamped 1 ms apart, judged 0.15 s on
        m.joints(robot.inverse(SAFE)[0], start + k * 0.001)
        m.pose(SAFE, start + k * 0.001)
        m.t = start + 0.15 + k * 0.0001
    assert m.stop and m.status[-1].reason & Reason.STALE_INPUT
    assert m.node.core.pose.rejected_age == 50 and m.node.core.joints.rejected_age == 50
    assert 0.1 < m.status[-1].age < 0.151          # 0.15 s minus the 49 ms the stamps ran ahead


# --- pose sources -----------------------------------------------------------------------------

def test_encoders_alone_monitor_from_joint_states(driven, robot: Robot) -> None:
    m = driven(pose_source='encoders', initial_pose=[0.09, 0.71, 0.0, 0.0])
    path = [SAFE + (UNSAFE - SAFE) * k / 40 for k in range(41)]
    for x in path:
        m.joints(robot.inverse(x)[0])
        m.advance(DT)
    assert len(m.status) == len(path)
    assert all(s.source == SingularityStatus.SOURCE_ENCODERS for s in m.status)
    np.testing.assert_allclose(m.status[0].pose, SAFE, atol=1e-9)
    np.testing.assert_allclose(m.status[-1].pose, UNSAFE, atol=1e-9)
    ind = robot.indices(UNSAFE)
    assert m.status[-1].det_jd == pytest.approx(ind.det_jd[0], rel=1e-9)
    first_stop = next(k for k, s in enumerate(m.status) if s.stop)
    assert first_stop > 0 and not m.status[0].stop
    ind = robot.indices(np.array(path))
    unsafe = (np.abs(ind.det_jd) < 0.015) | (ind.omega_min_deg < 1.8)
    assert unsafe[first_stop] and not unsafe[:first_stop].any()
    assert all(s.stop for s in m.status[first_stop:])
    assert (m.status[5].header.stamp.sec + m.status[5].header.stamp.nanosec * 1e-9
            == pytest.approx(m.status[0].header.stamp.sec + 5 * DT, abs=1e-6))


def test_both_sources_stop_when_the_encoder_pose_is_unsafe(driven, robot: Robot) -> None:
    """The pose stream is fine but late to the party: the joint state alone raises the stop."""
    m = driven()
    clean_run(m, robot)
    m.joints(robot.inverse(UNSAFE)[0])
    assert m.stop and m.node.core.latch.latched & Reason.DET_BELOW_LIMIT
    status = m.status[-1]
    np.testing.assert_allclose(status.encoder_pose, SAFE, atol=1e-9)   # last pose's pairing
    assert status.source == SingularityStatus.SOURCE_MOCAP


def test_both_sources_stop_when_they_disagree(driven, robot: Robot) -> None:
    m = driven()
    clean_run(m, robot)
    m.joints(robot.inverse(SAFE)[0])
    m.pose(SAFE_B)
    assert m.stop and m.status[-1].reason & Reason.IK_MISMATCH
    assert math.isfinite(m.status[-1].encoder_det_jd)


@pytest.mark.parametrize('source', ['both', 'mocap', 'encoders'])
def test_a_silent_required_stream_stops(driven, robot: Robot, source: str) -> None:
    m = driven(pose_source=source, initial_pose=list(SAFE))
    clean_run(m, robot)
    assert not m.stop
    for _ in range(10):                          # joint states go silent, poses keep coming
        m.pose(SAFE)
        m.advance(DT)
    assert m.stop and m.node.core.latch.latched & Reason.STALE_INPUT


# --- assembly mode ----------------------------------------------------------------------------

def test_accept_assembly_mode_relearns_without_clearing_the_stop(driven, robot: Robot) -> None:
    m = driven(assembly_mode=-1)                 # wrong expected sign: every sample stops
    clean_run(m, robot)
    assert m.stop and m.status[-1].reason & Reason.ASSEMBLY_MODE
    assert not m.reset().success
    response = m.accept_assembly_mode()
    assert response.success, response.message
    assert m.stop                                 # never clears the stop by itself
    assert m.node.core.mode_sign == 1
    clean_run(m, robot)
    assert m.stop and m.status[-1].reason == Reason.LATCHED
    assert m.reset().success and not m.stop


def test_accept_assembly_mode_is_refused_on_an_unsafe_pose(driven, robot: Robot) -> None:
    m = driven()
    clean_run(m, robot)
    pair(m, robot, UNSAFE)
    response = m.accept_assembly_mode()
    assert not response.success and 'DET_BELOW_LIMIT' in response.message
    m.pose(SAFE, quat=(math.nan, 0.0, 0.0, 1.0))
    assert not m.accept_assembly_mode().success


def test_det_sign_flip_stops_with_assembly_mode(driven, robot: Robot) -> None:
    m = driven()
    clean_run(m, robot)
    assert m.node.core.mode_sign == 1
    m.node.core.mode_sign = -1  # as if the robot had been started in the other mode
    pair(m, robot, SAFE)
    assert m.stop and m.status[-1].reason & Reason.ASSEMBLY_MODE


def test_reset_after_an_assembly_change(driven, robot: Robot) -> None:
    """
    Stop, relearn and reset after an assembly-mode change.

    The platform shows up in another assembly mode of the same actuator lengths (a real
    forward-kinematics solution of q(SAFE), det_jd of the other sign): stop, relearn, reset.
    """
    m = driven()
    clean_run(m, robot)
    q = robot.inverse(SAFE)[0]
    solutions = robot.forward(q)
    other = next(x for x, det, ok in zip(solutions.poses, solutions.det_jd, solutions.feasible)
                 if ok and det < 0)
    np.testing.assert_allclose(robot.inverse(other)[0], q, atol=1e-9)
    m.joints(q)
    m.pose(other)
    status = m.status[-1]
    assert (m.stop and status.reason & Reason.ASSEMBLY_MODE
            and not status.reason & Reason.IK_MISMATCH)
    assert not m.reset().success
    response = m.accept_assembly_mode()
    assert response.success, response.message
    assert m.node.core.mode_sign == -1 and m.stop
    clean_run(m, robot, other)
    assert m.status[-1].reason == Reason.LATCHED
    assert m.reset().success and not m.stop


# --- logging ----------------------------------------------------------------------------------

def test_problems_are_logged_once_per_episode(driven, robot: Robot) -> None:
    m = driven()
    lines: list[str] = []
    m.node.episodes._logger = type('L', (), {'warning': lines.append, 'info': lines.append})()
    clean_run(m, robot)
    for _ in range(20):
        m.joints(robot.inverse(SAFE)[0])
        m.pose(SAFE, quat=(math.nan, 0.0, 0.0, 1.0))
        m.advance(DT)
    clean_run(m, robot, seconds=0.1)
    for _ in range(20):
        m.joints(robot.inverse(SAFE)[0])
        m.pose(SAFE, quat=(math.nan, 0.0, 0.0, 1.0))
        m.advance(DT)
    rejected = [line for line in lines if 'pose rejected' in line]
    assert len(rejected) == 2, lines
    assert sum('cleared' in line and 'pose_input' in line for line in lines) == 1


# --- inputs: frames, transforms, workspace, publisher restarts ---------------------------------

def test_mocap_frame_id_is_enforced(driven, robot: Robot) -> None:
    m = driven(mocap_frame_id='optitrack')
    for _ in range(10):
        m.joints(robot.inverse(SAFE)[0])
        m.pose(SAFE, frame_id='optitrack')
        m.advance(DT)
    assert not m.stop
    m.joints(robot.inverse(SAFE)[0])
    m.pose(SAFE, frame_id='world')
    assert m.stop and m.status[-1].reason & Reason.BAD_INPUT
    assert "frame 'world' is not 'optitrack'" in m.status[-1].reason_text


def _transform(rotation: np.ndarray, translation) -> np.ndarray:
    out = np.eye(4)
    out[:3, :3], out[:3, 3] = rotation, translation
    return out


def _rot(axis: int, angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    i, j = [k for k in range(3) if k != axis]
    r = np.eye(3)
    r[i, i], r[i, j], r[j, i], r[j, j] = c, -s, s, c
    return r


def _quat(r: np.ndarray) -> list[float]:
    """(x, y, z, w) of a rotation matrix (w > 0 branch is enough for these test rotations)."""
    w = math.sqrt(max(0.0, 1.0 + r[0, 0] + r[1, 1] + r[2, 2])) / 2.0
    return [(r[2, 1] - r[1, 2]) / (4 * w), (r[0, 2] - r[2, 0]) / (4 * w),
            (r[1, 0] - r[0, 1]) / (4 * w), w]


def test_both_frame_transforms_through_the_node(driven, robot: Robot) -> None:
    """
    Recover the platform pose through both frame transforms in the node.

    Body pose in a Y-up mocap frame with the marker body offset from O_m: the node must
    recover the platform pose exactly (inverse transforms computed here with 4x4 matrices).
    """
    from pr_singularity_monitor.kinematics import rotation

    base_mocap = _transform(_rot(0, math.pi / 2), [0.1, -0.2, 0.3])        # mocap in base
    body_platform = _transform(_rot(2, math.radians(10.0)), [0.01, -0.02, -0.05])
    m = driven(mocap_to_base=[*base_mocap[:3, 3], *_quat(base_mocap[:3, :3])],
               body_to_platform=[*body_platform[:3, 3], *_quat(body_platform[:3, :3])])
    for x in (SAFE, SAFE_B):
        platform = _transform(rotation(x[2], x[3]), [x[0], 0.0, x[1]])
        body = np.linalg.inv(base_mocap) @ platform @ np.linalg.inv(body_platform)
        for _ in range(30):
            m.joints(robot.inverse(x)[0])
            m.node.on_pose(body_pose_msg(body[:3, 3], _quat(body[:3, :3]), m.t))
            m.advance(DT)
        np.testing.assert_allclose(m.status[-1].pose, x, atol=1e-9)
        assert m.status[-1].ik_residual < 1e-9
        assert m.status[-1].reason in (Reason.NONE, Reason.LATCHED), m.status[-1].reason_text
    assert m.reset().success and not m.stop       # the jump from SAFE to SAFE_B latched nothing


def body_pose_msg(position, quat, stamp_s: float):
    msg = pose_msg((0.0, 0.0, 0.0, 0.0), stamp_s)
    msg.pose.position.x, msg.pose.position.y, msg.pose.position.z = (float(v) for v in position)
    (msg.pose.orientation.x, msg.pose.orientation.y, msg.pose.orientation.z,
     msg.pose.orientation.w) = (float(v) for v in quat)
    return msg


def test_out_of_workspace_stops(driven, robot: Robot) -> None:
    m = driven()
    clean_run(m, robot)
    beyond = np.array([0.1, 0.7, 0.0, robot.geometry.psi_max + math.radians(2.0)])
    m.joints(robot.inverse(beyond)[0])
    m.pose(beyond)
    assert m.stop and m.status[-1].reason & Reason.OUT_OF_WORKSPACE
    assert 'psi' in m.status[-1].reason_text


def test_a_publisher_restart_whose_stamps_start_earlier(driven, robot: Robot) -> None:
    """
    Follow a publisher restart whose stamps start earlier; only a reset clears the stop.

    A simulation (or a replay with /clock) restarts: the node clock and both streams' stamps
    start 5 s earlier. The first samples go backwards (rejected, the stop latches), the streams
    are followed from their new stamps on, and a reset after reset_window_s of clean input
    clears the stop; nothing clears it by itself.
    """
    m = driven()
    clean_run(m, robot)
    m.node_offset = -5.0
    m.joints(robot.inverse(SAFE)[0], m.node_now)
    m.pose(SAFE, m.node_now)
    assert m.stop and 'backwards' in m.status[-1].reason_text
    for _ in range(40):
        m.joints(robot.inverse(SAFE)[0], m.node_now)
        m.pose(SAFE, m.node_now)
        m.advance(DT)
    assert m.stop and m.status[-1].reason == Reason.LATCHED
    assert m.reset().success and not m.stop


def test_samples_before_the_first_clock_message_are_not_judged(driven, robot: Robot) -> None:
    """
    Judge no sample before the first /clock message.

    use_sim_time: the node clock reads 0 until /clock arrives, which may be after the first
    samples. Those are NO_DATA (stop held, nothing latched); once /clock runs, the first clean
    pair clears the start-up stop. After that, a clock back at 0 is a latched stop.
    """
    m = driven()
    m.node_offset = -m.t                                   # node clock 0: no /clock yet
    stamp = 1700000000.0
    for k in range(5):
        m.joints(robot.inverse(SAFE)[0], stamp + k * DT)
        m.pose(SAFE, stamp + k * DT)
        m.advance(DT)
        m.node_offset = -m.t
    assert m.stop and all(s.stop for s in m.status) and all(m.stops)
    assert all(s.reason & Reason.NO_DATA and not s.reason & Reason.BAD_INPUT for s in m.status)
    assert 'no /clock' in m.status[-1].reason_text
    assert all(math.isnan(s.age) for s in m.status)        # no age without a running clock
    m.node_offset = stamp + 5 * DT - m.t                   # /clock arrives
    clean_run(m, robot)
    assert not m.stop and not m.status[-1].stop and m.status[-1].reason == Reason.NONE
    m.node_offset = -m.t                                   # the clock reads 0 again
    pair(m, robot, SAFE, pose_stamp=stamp + 1.0)
    assert m.stop and m.status[-1].reason & Reason.NO_DATA
    m.node_offset = stamp + 2.0 - m.t
    clean_run(m, robot)
    assert m.stop and m.status[-1].reason == Reason.LATCHED


def test_poses_before_the_first_joint_state_hold_the_start_up_stop_only(
        driven, robot: Robot) -> None:
    """
    Hold only the start-up stop for poses before the first joint state.

    The mocap stream starts 0.2 s (four pose timeouts) before the joint states: its poses
    are judged NO_DATA and keep the pose stream fresh, nothing latches, and the first clean
    pairs clear the start-up stop. Once that is over, poses without joint states latch.
    """
    m = driven(pose_timeout_s=0.05, joint_state_timeout_s=0.05)
    for _ in range(25):
        m.pose(SAFE)
        m.advance(DT)
    assert m.stop and all(s.reason == Reason.NO_DATA for s in m.status)
    assert not m.node.core.latch.latched & ~Reason.NO_DATA
    clean_run(m, robot, seconds=0.05)
    assert not m.stop and m.status[-1].reason == Reason.NONE
    m.node.core.history.clear()                      # as a re-based joint stream does
    m.pose(SAFE)
    assert m.stop and m.status[-1].reason & Reason.NO_DATA
