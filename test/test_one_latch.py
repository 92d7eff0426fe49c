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
One latch, one owner (issue 27): the state file's lock, watch and identity; meaningful limits.

Sequences through the node's callbacks on a fake clock (rosutil.DrivenMonitor): a second monitor
on the same file refuses to start and names the first; a file deleted, replaced or altered while
a monitor runs is written again within one watchdog period, so that a SIGKILL + respawn (a
destroy and a new monitor on the file) still holds the stop; a file for another build, other
limits or, with the encoders alone, the other assembly mode is a latched stop that says why.
"""

from __future__ import annotations

import json
import math
import os

import numpy as np
from pr_singularity_monitor.errors import ConfigError
from pr_singularity_monitor.kinematics import Robot
from pr_singularity_monitor.monitoring import persist
from pr_singularity_monitor.monitoring.decision import (DET_JD_LIMIT_FLOOR, Limits, LimitsError,
                                                        OMEGA_LIMIT_FLOOR_DEG, Reason)
import pytest

from rosutil import DrivenMonitor

HOME = np.array([0.0, 0.70, 0.0, 0.0])
SAFE = np.array([0.1, 0.7, 0.0, 0.0])
UNSAFE = np.array([0.087, 0.705, math.radians(-3.93), math.radians(3.38)])
DT = 0.01
ROBOT = Robot.default()


def q_of(x) -> list[float]:
    return [float(v) for v in ROBOT.inverse(np.asarray(x, float))[0]]


def run(m: DrivenMonitor, x, n: int = 30, encoders_only: bool = False) -> None:
    for _ in range(n):
        m.joints(q_of(x))
        if not encoders_only:
            m.pose(x)
        m.advance(DT)


def latch_unsafe(m: DrivenMonitor) -> None:
    run(m, SAFE)
    run(m, UNSAFE, 5)
    assert m.stop


def saved(path) -> dict:
    return json.loads(path.read_text())


# --- the lock -------------------------------------------------------------------------------

def test_a_second_monitor_on_the_same_file_refuses_to_start(driven, tmp_path) -> None:
    state = tmp_path / 'shared.json'
    first = driven(state_file=str(state))
    with pytest.raises(ConfigError, match='in use by another monitor') as err:
        driven(state_file=str(state))
    assert '/singularity_monitor' in str(err.value) and str(os.getpid()) in str(err.value)
    latch_unsafe(first)
    assert saved(state)['stopped'] is True          # the refused one wrote nothing
    first.destroy()                                  # its lock goes with it
    second = driven(state_file=str(state))
    run(second, SAFE)
    assert second.stop                               # the latch was one monitor's, and held


# --- the watch ------------------------------------------------------------------------------

@pytest.mark.parametrize('how', ['deleted', 'replaced', 'altered'])
def test_a_file_changed_under_a_latched_monitor_is_written_again(driven, tmp_path,
                                                                 how: str) -> None:
    state = tmp_path / 'watched.json'
    m = driven(state_file=str(state))
    latch_unsafe(m)
    clean = {**saved(state), 'stopped': False, 'latched_reason': 0}
    if how == 'deleted':
        state.unlink()
    elif how == 'replaced':                          # another inode, as an editor writes
        other = tmp_path / 'other.json'
        other.write_text(json.dumps(clean))
        os.replace(other, state)
    else:                                            # the same inode, other bytes
        with state.open('r+') as f:
            f.write(json.dumps(clean))
            f.truncate()
    m.advance(m.node.core.config.joint_timeout_s / 5)   # one watchdog period (the timer's call)
    assert saved(state)['stopped'] is True, how
    m.destroy()                                      # SIGKILL + respawn
    again = driven(state_file=str(state))
    run(again, SAFE)
    assert again.stop and again.status[-1].reason & Reason.LATCHED


def test_a_file_that_cannot_be_written_again_is_an_error_that_refuses_resets(
        driven, tmp_path, monkeypatch) -> None:
    state = tmp_path / 'watched.json'
    m = driven(state_file=str(state))
    latch_unsafe(m)
    state.unlink()

    def full(*_args, **_kw):
        raise OSError(28, 'No space left on device')
    monkeypatch.setattr(persist, 'save', full)
    m.advance(DT)
    assert 'cannot write the state file' in m.node.core.persist_error
    run(m, SAFE, 40)
    response = m.reset()
    assert not response.success and 'persist' in response.message
    assert m.stop


# --- the identity ---------------------------------------------------------------------------

def test_a_file_for_other_limits_is_a_latched_stop_not_a_clean_start(driven, tmp_path) -> None:
    state = tmp_path / 'build.json'
    m = driven(state_file=str(state), det_jd_limit=0.02)
    run(m, SAFE)
    assert not m.stop and saved(state)['stopped'] is False
    m.destroy()
    other = driven(state_file=str(state), det_jd_limit=0.015)
    run(other, SAFE)
    assert other.stop and other.status[-1].reason & Reason.LATCHED
    assert 'another build or other limits' in other.node.core.latch_note
    run(other, SAFE, 40)
    assert other.reset().success and not other.stop     # a reset after clean input clears it
    other.destroy()
    same = driven(state_file=str(state), det_jd_limit=0.015)
    run(same, SAFE)
    assert not same.stop                                 # its own file: a clean start


def test_a_file_without_a_digest_is_held_as_latched(driven, tmp_path) -> None:
    state = tmp_path / 'old.json'
    state.write_text(json.dumps({'format': persist.FORMAT, 'version': 2, 'stopped': False,
                                 'latched_reason': 0, 'armed': True, 'assembly_mode_sign': 1,
                                 'branch_pose': None}))
    m = driven(state_file=str(state))
    run(m, SAFE)
    assert m.stop and 'no digest' in m.node.core.latch_note
    assert m.node.core.latch.armed                       # forwarded to their stack at once


def other_mode_of_home() -> np.ndarray:
    """Return the forward-kinematics solution of HOME's lengths in the other assembly mode."""
    sols = ROBOT.forward(ROBOT.inverse(HOME)[0])
    home_sign = np.sign(ROBOT.indices(HOME).det_jd[0])
    other = [p for p, d in zip(sols.poses, sols.det_jd) if np.sign(d) == -home_sign]
    assert other, 'the test needs a solution of the home lengths in the other mode'
    return np.asarray(other[0])


def test_encoders_a_restored_branch_in_the_other_mode_is_never_believed(
        driven, tmp_path) -> None:
    """A latched file holding the other assembly mode of the home lengths, encoders at home."""
    state = tmp_path / 'enc.json'
    m = driven(state_file=str(state), pose_source='encoders')
    run(m, HOME, encoders_only=True)
    assert not m.stop
    digest = saved(state)['identity_digest']
    m.destroy()
    wrong = other_mode_of_home()
    wrong_det = float(ROBOT.indices(wrong).det_jd[0])
    state.write_text(json.dumps({
        'format': persist.FORMAT, 'version': persist.VERSION, 'stopped': True,
        'latched_reason': int(Reason.DET_BELOW_LIMIT), 'armed': True,
        'assembly_mode_sign': int(np.sign(wrong_det)), 'branch_pose': [float(v) for v in wrong],
        'identity_lost': False, 'identity_digest': digest}))
    again = driven(state_file=str(state), pose_source='encoders')
    run(again, HOME, encoders_only=True)
    assert again.stop and 'another assembly mode' in again.node.core.latch_note
    assert again.node.core.mode_sign == np.sign(ROBOT.indices(HOME).det_jd[0])
    run(again, HOME, 40, encoders_only=True)
    assert again.reset().success and not again.stop
    status = again.status[-1]
    assert np.sign(status.det_jd) == np.sign(ROBOT.indices(HOME).det_jd[0])   # the home mode
    np.testing.assert_allclose(status.pose, HOME, atol=1e-6)


def test_encoders_the_home_branch_wins_over_a_restored_one(driven, tmp_path) -> None:
    """Same mode, but the encoders are at initial_pose: initial_pose's solution is seeded."""
    state = tmp_path / 'enc.json'
    m = driven(state_file=str(state), pose_source='encoders')
    run(m, HOME, encoders_only=True)
    m.destroy()
    data = saved(state)
    data.update(stopped=True, latched_reason=int(Reason.DET_BELOW_LIMIT),
                branch_pose=[0.05, 0.72, 0.05, 0.1])      # elsewhere, the same mode
    state.write_text(json.dumps(data))
    again = driven(state_file=str(state), pose_source='encoders')
    run(again, HOME, encoders_only=True)
    np.testing.assert_allclose(again.status[-1].pose, HOME, atol=1e-6)


# --- limits that mean something -------------------------------------------------------------

@pytest.mark.parametrize('limits', [
    {'omega_limits_deg': [1e-300, 1.8, 1.8, 1.8, 1.8, 1.8]},
    {'omega_limits_deg': [1.8, 1.8, 0.0, 1.8, 1.8, OMEGA_LIMIT_FLOOR_DEG * 0.99]},
    {'omega_limit_deg': OMEGA_LIMIT_FLOOR_DEG * 0.99},
    {'det_jd_limit': DET_JD_LIMIT_FLOOR * 0.99},
    {'det_jd_limit': 1e-300},
])
def test_limits_below_the_noise_floor_are_start_up_errors(driven, limits) -> None:
    with pytest.raises(LimitsError, match='floor'):
        Limits(**limits)
    with pytest.raises(ConfigError):
        driven(**limits)


def test_limits_at_the_floors_and_pairs_left_out_are_accepted(driven) -> None:
    m = driven(det_jd_limit=DET_JD_LIMIT_FLOOR,
               omega_limits_deg=[OMEGA_LIMIT_FLOOR_DEG, 1.8, 0.0, 1.8, 1.8, 1.8])
    assert m.node.limits.unjudged_pairs == ('14',)


def test_the_omega_floor_is_above_three_noise_sigmas_at_aligned_poses() -> None:
    """
    Re-derive the floor's premise independently: sample poses near pair 34's alignment.

    Mocap noise 0.1 mm / 0.05 deg (1 sigma) on x, z, theta, psi; the floor must exceed three
    times the median Omega sigma there, so that a truly aligned pair reads below the floor on
    at least 99.7 % of samples (of a half-normal).
    """
    rng = np.random.default_rng(7)
    centre = UNSAFE                                  # Omega_34 ~ 0.8 deg here
    poses = centre + rng.normal(size=(200, 4)) * np.array([5e-3, 5e-3, 0.02, 0.02])
    sigma = np.array([1e-4, 1e-4, math.radians(0.05), math.radians(0.05)])
    base = ROBOT.indices(poses).omega_deg
    spread = np.std([ROBOT.indices(poses + rng.normal(size=poses.shape) * sigma).omega_deg - base
                     for _ in range(50)], axis=0).max(axis=1)
    assert OMEGA_LIMIT_FLOOR_DEG >= 3.0 * float(np.median(spread)), np.median(spread)


# --- the outside attack on the first version (issue 27 review) -------------------------------

def test_a_symlink_or_a_hard_link_to_a_held_file_is_refused(driven, tmp_path) -> None:
    state = tmp_path / 'a.json'
    first = driven(state_file=str(state))
    (tmp_path / 'link.json').symlink_to(state)
    with pytest.raises(ConfigError, match='in use by another monitor'):
        driven(state_file=str(tmp_path / 'link.json'))       # the same real file, the same lock
    os.link(state, tmp_path / 'hard.json')
    with pytest.raises(ConfigError, match='hard links'):
        driven(state_file=str(tmp_path / 'hard.json'))
    assert not first.node.core.persist_error


def test_a_deleted_lock_file_is_taken_again_before_a_second_monitor_can(driven,
                                                                        tmp_path) -> None:
    state = tmp_path / 'a.json'
    first = driven(state_file=str(state))
    (tmp_path / 'a.json.lock').unlink()
    first.advance(DT)                                   # one watchdog period
    with pytest.raises(ConfigError, match='in use by another monitor'):
        driven(state_file=str(state))
    assert not first.node.core.persist_error


def test_a_second_monitor_that_wins_the_race_for_a_deleted_lock_stops_the_first(
        driven, tmp_path) -> None:
    state = tmp_path / 'a.json'
    first = driven(state_file=str(state))
    run(first, SAFE)
    assert not first.stop
    (tmp_path / 'a.json.lock').unlink()
    second = driven(state_file=str(state))              # before the first's next period
    first.advance(DT)
    assert first.stop and 'held by another process' in first.node.core.persist_error
    run(first, SAFE, 40)
    assert not first.reset().success                    # not one owner's latch any more
    second.destroy()


def test_an_edit_that_keeps_size_and_modification_time_is_seen(driven, tmp_path) -> None:
    state = tmp_path / 'a.json'
    m = driven(state_file=str(state))
    latch_unsafe(m)
    st = os.stat(state)
    text = state.read_text()
    forged = text.replace('"stopped": true', '"stopped": false').replace('}', '', 1)
    forged = forged[:len(text) - 1] + '}'
    forged = (forged + ' ' * len(text))[:len(text)]
    with state.open('r+') as f:
        f.write(forged)
    os.utime(state, ns=(st.st_atime_ns, st.st_mtime_ns))
    m.advance(DT)
    assert saved(state)['stopped'] is True


def test_a_state_file_that_cannot_be_written_at_start_holds_the_stop(driven, tmp_path,
                                                                     monkeypatch) -> None:
    """Latched, the file deleted, the folder read-only, SIGKILL + respawn: no clean start."""
    state = tmp_path / 'a.json'
    m = driven(state_file=str(state))
    latch_unsafe(m)
    m.destroy()
    state.unlink()

    def read_only(*_args, **_kw):
        raise OSError(30, 'Read-only file system')
    monkeypatch.setattr(persist, 'save', read_only)
    again = driven(state_file=str(state))
    run(again, SAFE, 40)
    assert again.stop and again.node.core.latch.armed
    assert not again.reset().success


def test_a_fifo_at_the_state_file_path_neither_hangs_nor_starts_clean(driven, tmp_path) -> None:
    state = tmp_path / 'fifo.json'
    os.mkfifo(state)
    m = driven(state_file=str(state))                   # returns: no blocking open
    run(m, SAFE)
    assert m.stop and 'not a regular file' in m.node.core.latch_note
    assert state.is_file() and saved(state)['stopped'] is True      # replaced by ours


def test_encoders_another_solution_of_the_same_mode_is_not_believed(driven, tmp_path) -> None:
    """The review's R7: the file's branch solves the same lengths, same det_jd sign."""
    state = tmp_path / 'enc.json'
    p = np.array([0.05, 0.72, 0.0, 0.05])
    q = ROBOT.inverse(p)[0]
    sols = ROBOT.forward(q)
    here = np.sign(ROBOT.indices(p).det_jd[0])
    others = [x for x, d in zip(sols.poses, sols.det_jd)
              if np.sign(d) == here and np.max(np.abs(x - p)) > 0.05]
    assert others, 'the case needs another same-mode solution of these lengths'
    m = driven(state_file=str(state), pose_source='encoders')
    digest = m.node.core.digest
    m.destroy()
    state.write_text(json.dumps({
        'format': persist.FORMAT, 'version': persist.VERSION, 'stopped': True,
        'latched_reason': int(Reason.BAD_INPUT), 'armed': True,
        'assembly_mode_sign': int(here), 'branch_pose': [float(v) for v in others[0]],
        'identity_lost': False, 'identity_digest': digest}))
    again = driven(state_file=str(state), pose_source='encoders')
    run(again, p, 40, encoders_only=True)
    assert again.stop and 'initial_pose does not select' in again.node.core.latch_note
    assert not again.reset().success                   # the branch is not known: not seeded


def test_a_subscriber_that_joins_a_latched_stop_hears_it_at_once(driven, ros_context) -> None:
    """The review's R1: a generator started while latched, before any republish."""
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node
    from std_msgs.msg import Bool

    from test_pr4dof_profile import Pr4dofDriven
    m = driven(cls=Pr4dofDriven)
    robot = Robot.default()
    for _ in range(30):
        m.pr_pair(robot, SAFE)
    for _ in range(5):
        m.pr_pair(robot, UNSAFE)
    assert m.stop
    got: list[bool] = []
    their = Node('their_generator', context=ros_context)
    their.create_subscription(Bool, 'singularity_external_stop', lambda msg: got.append(msg.data),
                              1)
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(their)
    for timer in m.node.timers:                         # no republish: only the match speaks
        timer.cancel()
    executor.add_node(m.node)
    try:
        from rosutil import spin_until
        assert spin_until(executor, lambda: bool(got), 10.0)
        assert got[0] is True
    finally:
        executor.remove_node(m.node)
        executor.shutdown()
        their.destroy_node()


# --- the second outside attack --------------------------------------------------------------

def test_a_lock_that_cannot_be_taken_is_a_latched_stop_with_resets_refused(driven,
                                                                           tmp_path) -> None:
    """A directory planted at <state>.lock: no lock, so no monitor may act as the one owner."""
    state = tmp_path / 'a.json'
    (tmp_path / 'a.json.lock').mkdir()
    a = driven(state_file=str(state))
    b = driven(state_file=str(state))
    for m in (a, b):
        run(m, SAFE, 40)
        assert m.stop and 'cannot lock' in m.node.core.persist_error
        assert not m.reset().success


@pytest.mark.parametrize('content', [b'\xff\xfe{', b'[' * 100000,
                                     b'{"format": "x", "format": "y"}'],
                         ids=['not utf-8', 'nested', 'duplicate keys'])
def test_a_corrupt_state_file_never_stops_the_start(driven, tmp_path, content: bytes) -> None:
    state = tmp_path / 'bad.json'
    state.write_bytes(content)
    m = driven(state_file=str(state))
    run(m, SAFE)
    assert m.stop and 'corrupt' in m.node.core.latch_note
    assert m.node.core.latch.armed                       # the external stop says it at once


def test_an_unarmed_file_with_a_judged_reason_is_corrupt(driven, tmp_path) -> None:
    """Treat armed false with a judged reason as forged: only the start-up stop is unarmed."""
    first = driven()
    digest = first.node.core.digest
    first.destroy()
    state = tmp_path / 'state.json'
    state.write_text(json.dumps({
        'format': persist.FORMAT, 'version': persist.VERSION, 'stopped': True,
        'latched_reason': int(Reason.DET_BELOW_LIMIT), 'armed': False, 'assembly_mode_sign': 0,
        'branch_pose': None, 'identity_digest': digest}))
    m = driven()
    run(m, SAFE)
    assert m.stop and 'corrupt' in m.node.core.latch_note


def test_a_directory_at_the_state_file_path_holds_the_stop(driven, tmp_path) -> None:
    state = tmp_path / 'd.json'
    state.mkdir()
    m = driven(state_file=str(state))                    # starts (no misleading refusal)
    run(m, SAFE, 40)
    assert m.stop and not m.reset().success


def test_a_file_replaced_right_after_our_write_is_not_taken_for_ours(tmp_path) -> None:
    """Written.record gets the inode save wrote: another file in between is seen as replaced."""
    path = tmp_path / 's.json'
    written = persist.Written(path)
    inode = persist.save(path, persist.LatchState(True, 2, 1, None))
    other = tmp_path / 'other.json'
    other.write_text('{}')
    os.replace(other, path)                              # between the rename and the stat
    written.record(inode)
    assert written.changed() == 'replaced by another file'
