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
The edges of the stop's promise (issue 18), through the node's own callbacks on a fake clock.

The edges: absurd joint values, encoder glitches (one message, a second publisher), seeding of the
encoder branch (a wrong initial_pose, a start away from home, accept_assembly_mode at a singular
pose), the latched NO_DATA restart, a state file that cannot be written, and the parameters checked
together. The real-process cases (SIGTERM, SIGKILL and the deadline, a negative /clock, namespaces,
full and read-only disks) are in test_edges_processes.py.
"""

from __future__ import annotations

import functools
import json
import math

import numpy as np
from pr_singularity_monitor.errors import ConfigError
from pr_singularity_monitor.kinematics import Robot
from pr_singularity_monitor.monitoring import persist
from pr_singularity_monitor.monitoring.decision import Reason
from pr_singularity_monitor.nodes.monitor import check_together, PARAMETERS
from pr_singularity_monitor.nodes.runner import _Stop, guarded_spin
import pytest
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rosutil import array_h, DrivenMonitor

HOME = np.array([0.0, 0.70, 0.0, 0.0])
# The review's poses (x m, z m, theta rad, psi rad): P safe, U singular (det 0.0056, Omega_min
# 0.07 deg), M on the way to P2, P2 singular (det 0.00046).
P = np.array([-0.013973, 0.833158, 0.075293, 0.123136])
U = np.array([-0.08636, 0.817544, -0.099196, 0.307437])
M = np.array([-0.1098, 0.7113, math.radians(0.55), math.radians(45.35)])
P2 = np.array([0.076, 0.703, math.radians(3.1), math.radians(56.0)])
GLITCH = [0.825389, 0.945863, 0.829952, 0.921134]       # inside the strokes, itself "OK"
DT = 0.01
ROBOT = Robot.default()


@pytest.fixture()
def driven(driven):
    """Narrow conftest's driven monitors to a real actuator speed limit (0.5 m/s)."""
    return functools.partial(driven, max_actuator_speed_m_s=0.5)


def walk(a: np.ndarray, b: np.ndarray, seconds: float) -> list[np.ndarray]:
    """Poses from a to b in straight steps of DT (slow enough for any real actuator)."""
    n = max(int(seconds / DT), 1)
    return [a + (b - a) * k / n for k in range(1, n + 1)]


def encoders(m: DrivenMonitor, path: list[np.ndarray]) -> None:
    for x in path:
        m.joints(ROBOT.inverse(x)[0])
        m.advance(DT)


def true_indices(x: np.ndarray) -> tuple[float, float]:
    ind = ROBOT.indices(x)
    return float(ind.det_jd[0]), float(ind.omega_min_deg[0])


# --- 1. never crash on input ----------------------------------------------------------------

@pytest.mark.parametrize('source', ['both', 'mocap', 'encoders'])
@pytest.mark.parametrize('value', [1e308, 1e307, -1e308, 5e-324, -0.0, math.inf, 1e6])
def test_absurd_joint_values_latch_bad_input(driven, source: str, value: float) -> None:
    m = driven(pose_source=source)
    for _ in range(30):
        m.joints(ROBOT.inverse(HOME)[0])
        if source != 'encoders':
            m.pose(HOME)
        m.advance(DT)
    assert not m.stop
    m.joints([value, 0.75, 0.75, 0.72])
    assert m.stop and m.node.core.latch.latched & Reason.BAD_INPUT
    m.advance(DT)
    for _ in range(20):                     # the node lives on, and the stop stays latched
        m.joints(ROBOT.inverse(HOME)[0])
        if source != 'encoders':
            m.pose(HOME)
        m.advance(DT)
    assert m.stop and m.stops[-1] is True


def test_absurd_values_through_the_pr4dof_profile(driven) -> None:
    m = driven(input_profile='pr4dof', max_repeated_poses=0)
    for _ in range(30):
        m.node.pr4dof.on_joint_position(array_h(ROBOT.inverse(HOME)[0], m.node_now))
        m.node.pr4dof.on_sync_pose(array_h(HOME, m.node_now))
        m.advance(DT)
    assert not m.stop
    m.node.pr4dof.on_joint_position(array_h([1e308, 0.75, 0.75, 0.72], m.node_now))
    m.node.pr4dof.on_sync_pose(array_h([1e308, 0.7, 0.0, 0.0], m.node_now + 1e-4))
    assert m.stop and m.node.core.latch.latched & Reason.BAD_INPUT


def test_an_exception_in_a_callback_latches_a_stop_and_the_node_runs_on(driven) -> None:
    m = driven(pose_source='encoders')
    encoders(m, [HOME] * 30)
    assert not m.stop
    m.node.core.on_joint_state = None        # any bug: calling it raises TypeError
    m.joints(ROBOT.inverse(HOME)[0])
    assert m.stop and m.node.core.latch.latched & Reason.BAD_INPUT
    assert m.stops[-1] is True


def test_the_guarded_spin_survives_a_raising_callback(ros_context) -> None:
    """
    Check that what escapes a callback out of the executor goes to the node; it spins on.

    rclpy's own /clock handler raises on a negative time; the executor spins on.
    """
    node = Node('raiser', context=ros_context)
    ticks, errors = [], []

    def tick() -> None:
        ticks.append(1)
        if len(ticks) == 2:
            raise ValueError('negative nanoseconds')
    node.create_timer(0.01, tick)
    ex = SingleThreadedExecutor(context=ros_context)
    ex.add_node(node)
    stop = _Stop()
    node.create_timer(0.2, lambda: stop(15, None))
    guarded_spin(node, ex, errors.append, stop, period_s=0.01)
    assert [type(e) for e in errors] == [ValueError] and len(ticks) > 3
    node.destroy_node()


# --- 3. the encoder branch is never trusted blindly -----------------------------------------

def test_one_encoder_glitch_does_not_move_the_branch(driven) -> None:
    m = driven(pose_source='encoders')
    encoders(m, walk(HOME, P, 1.0))
    m.joints(GLITCH)                                     # one message, inside the strokes
    glitch = m.status[-1]
    assert glitch.stop and glitch.reason & Reason.BAD_INPUT and 'glitch' in glitch.reason_text
    m.advance(DT)
    encoders(m, walk(P, U, 1.0))
    det, omega = true_indices(U)
    last = m.status[-1]
    assert last.stop and last.level == 2
    assert last.encoder_det_jd == pytest.approx(det, abs=1e-6)     # still the true branch
    assert last.omega_min_deg == pytest.approx(omega, abs=1e-4)


def test_a_second_publisher_of_glitches_is_rejected_sample_by_sample(driven) -> None:
    """Another node publishes the glitch on /joint_states between the real samples."""
    m = driven(pose_source='encoders')
    encoders(m, walk(HOME, P, 1.0))
    glitches = 0
    for x in walk(P, U, 1.0):
        m.joints(ROBOT.inverse(x)[0])
        m.advance(DT / 2)
        m.joints(GLITCH)
        glitches += bool(m.status[-1].reason & Reason.BAD_INPUT)
        m.advance(DT / 2)
    assert glitches == 100
    det, _ = true_indices(U)
    real = m.status[-2]
    assert real.stop and real.encoder_det_jd == pytest.approx(det, abs=1e-6)


def test_a_jump_off_the_first_order_path_loses_the_branch(driven) -> None:
    """
    Check that a tracked step far off its first-order prediction is another branch.

    A tracked step that leaves its first-order prediction A^-1 dq by more than half of it
    is another branch: ASSEMBLY_MODE, and with encoders the branch is unknown until seeded.
    """
    from pr_singularity_monitor.monitoring import core
    m = driven(pose_source='encoders')
    encoders(m, walk(HOME, P, 1.0))
    assert not m.stop
    saved = core.CONTINUITY_FACTOR
    core.CONTINUITY_FACTOR = 0.0          # every step now counts as off its first-order path
    try:
        x = P + (U - P) / 100
        m.joints(ROBOT.inverse(x)[0])
    finally:
        core.CONTINUITY_FACTOR = saved
    assert m.stop and m.status[-1].reason & Reason.ASSEMBLY_MODE
    m.advance(DT)
    encoders(m, walk(x, U, 0.5))
    assert all(s.stop and 'branch unknown' in s.reason_text for s in m.status[-50:])
    assert not m.reset().success


def test_accept_and_reset_at_a_singular_pose_are_refused(driven) -> None:
    m = driven(pose_source='encoders')
    encoders(m, walk(HOME, M, 1.0) + walk(M, P2, 1.0))
    assert m.stop                                       # correctly, on the way
    response = m.accept_assembly_mode()
    assert not response.success and 'disambiguated' in response.message
    encoders(m, [P2] * 30)
    assert not m.reset().success
    assert m.stop and m.status[-1].stop


def test_accept_assembly_mode_at_home_relearns_and_a_reset_follows(driven) -> None:
    m = driven(pose_source='encoders')
    encoders(m, walk(HOME, M, 1.0) + walk(M, HOME, 1.0))
    assert m.stop
    assert m.accept_assembly_mode().success
    encoders(m, [HOME] * 30)
    assert m.reset().success and not m.stop


@pytest.mark.parametrize('initial', [[0.1, 0.75, 0.1, 0.2], [0.0, 5.0, 0.0, 0.0]])
def test_a_wrong_initial_pose_never_reads_ok(driven, initial: list) -> None:
    m = driven(pose_source='encoders', initial_pose=initial)
    encoders(m, [HOME] * 40)
    assert m.stop and all(s.stop for s in m.status)
    assert 'branch unknown' in m.status[-1].reason_text
    assert not m.reset().success


@pytest.mark.parametrize('where', [U, P2, P])
def test_a_start_away_from_home_never_reads_ok(driven, where: np.ndarray) -> None:
    m = driven(pose_source='encoders')
    encoders(m, [where] * 40)
    assert m.stop and all(s.stop and math.isnan(s.det_jd) for s in m.status)
    assert 'branch unknown' in m.status[-1].reason_text


def test_a_restart_on_a_latched_branch_reseeds_only_where_the_robot_is(driven, tmp_path) -> None:
    first = driven(pose_source='encoders')
    encoders(first, walk(HOME, P, 1.0))
    first.joints(GLITCH)                                  # a latched stop, branch at P
    assert first.stop
    saved = json.loads((tmp_path / 'state.json').read_text())
    assert saved['branch_pose'] == pytest.approx(list(P), abs=1e-9)
    first.destroy()
    second = driven(pose_source='encoders')
    encoders(second, [P] * 30)                            # the robot stayed at P: seeded there
    det, _ = true_indices(P)
    assert second.stop and second.status[-1].encoder_det_jd == pytest.approx(det, abs=1e-9)
    assert second.reset().success


# --- 4. the state file ----------------------------------------------------------------------

def test_a_latched_no_data_stop_is_restored_latched(driven, tmp_path) -> None:
    (tmp_path / 'state.json').write_text(json.dumps({
        'format': persist.FORMAT, 'version': 2, 'stopped': True, 'latched_reason': 64,
        'armed': True, 'assembly_mode_sign': 0, 'branch_pose': None}))
    m = driven()
    for _ in range(40):
        m.joints(ROBOT.inverse(HOME)[0])
        m.pose(HOME)
        m.advance(DT)
    assert m.stop and m.status[-1].latched_reason & Reason.NO_DATA
    assert m.reset().success and not m.stop


def test_the_start_up_stop_in_a_state_file_is_a_clean_start(driven, tmp_path) -> None:
    first = driven()                                      # the digest of this build and limits
    digest = first.node.core.digest
    first.destroy()
    (tmp_path / 'state.json').write_text(json.dumps({
        'format': persist.FORMAT, 'version': persist.VERSION, 'stopped': True,
        'latched_reason': 64, 'armed': False, 'assembly_mode_sign': 0, 'branch_pose': None,
        'identity_digest': digest}))
    m = driven()
    m.joints(ROBOT.inverse(HOME)[0])
    m.pose(HOME)
    assert not m.stop


def test_a_clock_back_at_zero_latches_and_survives_a_restart(driven) -> None:
    """The review's case 6: NO_DATA latched after /clock returned to 0, then SIGKILL."""
    m = driven()
    for _ in range(30):
        m.joints(ROBOT.inverse(HOME)[0])
        m.pose(HOME)
        m.advance(DT)
    assert not m.stop
    m.node_offset = -m.t                                  # the sim clock reads 0 again
    m.joints(ROBOT.inverse(HOME)[0])
    assert m.stop
    m.destroy()
    again = driven()
    for _ in range(30):
        again.joints(ROBOT.inverse(HOME)[0])
        again.pose(HOME)
        again.advance(DT)
    assert again.stop


def test_a_state_file_that_cannot_be_written_refuses_resets(driven, tmp_path) -> None:
    blocker = tmp_path / 'not-a-folder'
    blocker.write_text('')
    m = driven(state_file=str(blocker / 'state.json'))
    for _ in range(30):
        m.joints(ROBOT.inverse(HOME)[0])
        m.pose(HOME)
        m.advance(DT)
    m.joints(ROBOT.inverse(U)[0])                          # a stop that cannot be persisted
    assert m.stop and m.node.core.persist_error
    for _ in range(40):
        m.joints(ROBOT.inverse(HOME)[0])
        m.pose(HOME)
        m.advance(DT)
    response = m.reset()
    assert not response.success and 'state file' in response.message and m.stop


def test_default_state_file_is_per_fully_qualified_name(tmp_path) -> None:
    one = persist.default_path('/robot1/singularity_monitor', str(tmp_path))
    two = persist.default_path('/robot2/singularity_monitor', str(tmp_path))
    assert one != two and one.parent.name == 'robot1' and one.name == 'singularity_monitor.json'
    assert persist.default_path('/singularity_monitor', str(tmp_path)).parent == \
        tmp_path / 'pr_singularity_monitor'
    with pytest.raises(ValueError):
        persist.default_path('/../x', str(tmp_path))


# --- 5. parameters checked together ---------------------------------------------------------

DEFAULTS = {spec.name: spec.default for spec in PARAMETERS}


@pytest.mark.parametrize(('changes', 'named'), [
    ({'watchdog_period_s': 5.0, 'pose_timeout_s': 0.25, 'joint_state_timeout_s': 0.25},
     ('watchdog_period_s', 'pose_timeout_s')),
    ({'watchdog_period_s': 0.2, 'reset_window_s': 0.3, 'pose_timeout_s': 1.0,
      'joint_state_timeout_s': 1.0}, ('reset_window_s', 'watchdog_period_s')),
])
def test_parameters_are_checked_together(changes: dict, named: tuple) -> None:
    with pytest.raises(ConfigError) as err:
        check_together({**DEFAULTS, **changes})
    assert all(name in str(err.value) for name in named)
    check_together(DEFAULTS)


@pytest.mark.parametrize(('name', 'value'), [
    ('max_sample_age_s', 3600.0), ('max_future_s', 3600.0), ('max_stamp_skew_s', 5.0),
    ('branch_tolerance_deg', 90.0), ('branch_tolerance_m', 0.5), ('reset_window_s', 0.0)])
def test_indefensible_tolerances_are_refused(driven, name: str, value: float) -> None:
    with pytest.raises(ConfigError, match=name):
        driven(**{name: value})


def test_a_reset_needs_three_clean_samples(driven) -> None:
    """
    Check that with reset_window_s of 1 ms two input periods are still required.

    The review reset after one pair with reset_window_s 0.
    """
    m = driven(reset_window_s=0.001, watchdog_period_s=0.0005)
    for _ in range(30):
        m.joints(ROBOT.inverse(HOME)[0])
        m.pose(HOME)
        m.advance(DT)
    m.joints(ROBOT.inverse(U)[0])
    m.pose(U)
    assert m.stop
    m.advance(DT)
    m.joints(ROBOT.inverse(HOME)[0])
    m.pose(HOME)
    m.advance(DT)
    assert not m.reset().success
    for _ in range(3):
        m.joints(ROBOT.inverse(HOME)[0])
        m.pose(HOME)
        m.advance(DT)
    assert m.reset().success
