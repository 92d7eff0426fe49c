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
The independent attack on the edge rules, as tests through the node's callbacks.

An outside attack on the first version of the edge rules found a glitch that still moved the
encoder branch (after a re-based stream, a silence, a stamp set ahead, or a second publisher
stamping ahead), a logger that raised inside the never-crash guard, and a state file whose
impossible reason bits broke every status. Each is held here; the attack's sequences are the
review's poses of test_failsafe_edges.py.
"""

from __future__ import annotations

import errno
import functools
import json
import math

import numpy as np
from pr_singularity_monitor.kinematics import Robot
from pr_singularity_monitor.monitoring import persist
from pr_singularity_monitor.monitoring.decision import Reason
import pytest

from rosutil import DrivenMonitor

HOME = np.array([0.0, 0.70, 0.0, 0.0])
P = np.array([-0.013973, 0.833158, 0.075293, 0.123136])
U = np.array([-0.08636, 0.817544, -0.099196, 0.307437])
M = np.array([-0.1098, 0.7113, math.radians(0.55), math.radians(45.35)])
GLITCH = [0.825389, 0.945863, 0.829952, 0.921134]
DT = 0.01
ROBOT = Robot.default()


@pytest.fixture()
def driven(driven):
    """Narrow conftest's driven monitors to a real actuator speed limit (0.5 m/s)."""
    return functools.partial(driven, max_actuator_speed_m_s=0.5)


def q_of(x: np.ndarray) -> list[float]:
    return [float(v) for v in ROBOT.inverse(np.asarray(x, float))[0]]


def walk(a: np.ndarray, b: np.ndarray, seconds: float) -> list[np.ndarray]:
    n = max(int(seconds / DT), 1)
    return [a + (b - a) * k / n for k in range(1, n + 1)]


def encoders(m: DrivenMonitor, path: list[np.ndarray]) -> None:
    for x in path:
        m.joints(q_of(x))
        m.advance(DT)


def true_det(x: np.ndarray) -> float:
    return float(ROBOT.indices(np.asarray(x, float)).det_jd[0])


def resume_reset_and_walk_to_u(m: DrivenMonitor) -> None:
    """Resume the real stream at P for 2 s, reset (the branch is still the true one), go to U."""
    encoders(m, [P] * 200)
    assert m.reset().success
    encoders(m, walk(P, U, 1.0))


@pytest.mark.parametrize('how', ['re-based', 'after a silence', 'stamped ahead',
                                 'second publisher stamping ahead'])
def test_a_glitch_never_moves_the_branch(driven, how: str) -> None:
    """
    Reject the review's glitch however its stamp is set, and keep the true branch.

    The speed allowance is capped at 20 mm whatever the stamps say, and a re-base keeps the
    reference (dt from receipt times): at U the status carries the true det_jd and STOP.
    """
    m = driven(pose_source='encoders')
    encoders(m, walk(HOME, P, 1.0))
    assert not m.stop
    last = m.node_now - DT
    if how == 're-based':
        m.joints(q_of(P), stamp_s=last - 0.005)          # backwards: the stream is re-based
        m.joints(GLITCH, stamp_s=last - 0.004)
    elif how == 'after a silence':
        m.advance(1.0)
        m.joints(GLITCH)
    elif how == 'stamped ahead':
        m.advance(0.1)
        m.joints(GLITCH, stamp_s=m.node_now + 0.0999)
    else:
        m.joints(q_of(P), stamp_s=m.node_now + 0.05)     # the forger's sample, ahead
        m.joints(q_of(P))                                 # the real one now reads backwards
        m.joints(GLITCH, stamp_s=m.node_now + 0.006)
    glitch = m.status[-1]
    assert glitch.stop and glitch.reason & Reason.BAD_INPUT and 'glitch' in glitch.reason_text
    m.advance(DT)
    resume_reset_and_walk_to_u(m)
    at_u = m.status[-1]
    assert at_u.stop and at_u.encoder_det_jd == pytest.approx(true_det(U), abs=1e-6)


def test_a_move_while_unobserved_drops_the_branch(driven) -> None:
    """Take three agreeing too-large steps as a move while unobserved: branch unknown, no reset."""
    m = driven(pose_source='encoders')
    encoders(m, walk(HOME, P, 1.0))
    far = q_of(P + np.array([0.15, 0.0, 0.0, 0.0]))       # the robot moved 150 mm unseen
    for _ in range(3):
        m.joints(far)
        m.advance(DT)
    assert m.stop and m.status[-1].reason & Reason.ASSEMBLY_MODE
    assert 'moved' in m.status[-1].reason_text
    for _ in range(30):
        m.joints(far)
        m.advance(DT)
    assert all(s.stop and 'branch unknown' in s.reason_text for s in m.status[-30:])
    assert not m.reset().success


def test_a_lost_identity_needs_accept_assembly_mode_even_after_a_restart(driven) -> None:
    """Seed again, after the tracked pose came near a singularity, only by an operator's accept."""
    m = driven(pose_source='encoders')
    encoders(m, walk(HOME, M, 1.0) + walk(M, HOME, 1.0))
    assert m.stop
    encoders(m, [HOME] * 30)
    assert not m.reset().success                         # back home is not enough by itself
    m.destroy()
    again = driven(pose_source='encoders')               # nor is a restart
    encoders(again, [HOME] * 30)
    assert again.stop and not again.reset().success
    assert 'accept_assembly_mode' in again.status[-1].reason_text
    assert again.accept_assembly_mode().success
    encoders(again, [HOME] * 30)
    assert again.reset().success and not again.stop


def test_an_error_episode_after_a_warning_still_latches(driven) -> None:
    """
    Log WARN and ERROR from separate call sites, and latch before logging.

    rclpy refuses a call site whose severity changes; logging is left on here (the stateful
    test turns it off).
    """
    m = driven(pose_source='encoders')
    encoders(m, [HOME] * 30)
    m.joints(q_of(HOME), stamp_s=0.0)                    # a rejected sample: a WARN episode
    encoders(m, [HOME] * 30)
    assert m.reset().success and not m.stop
    m.node.core.on_joint_state = None                    # any bug: an ERROR episode
    m.joints(q_of(HOME))
    assert m.stop and m.stops[-1] is True


def test_a_disk_fault_after_a_warning_still_latches_and_publishes(driven, monkeypatch) -> None:
    """Latch and publish the stop when the state file fails after a WARN episode."""
    m = driven()
    for _ in range(30):
        m.joints(q_of(HOME))
        m.pose(HOME)
        m.advance(DT)
    m.joints(q_of(HOME), stamp_s=0.0)                    # WARN episode
    for _ in range(30):
        m.joints(q_of(HOME))
        m.pose(HOME)
        m.advance(DT)
    assert m.reset().success

    def full(path, state):
        raise OSError(errno.ENOSPC, 'No space left on device')
    monkeypatch.setattr(persist, 'save', full)
    m.joints(q_of(U))
    m.pose(U)
    assert m.stop and m.stops[-1] is True and m.node.core.persist_error


def test_impossible_reason_bits_in_a_state_file_are_corrupt(driven, tmp_path) -> None:
    """Treat a state file with reason bits no reason has as corrupt, and publish statuses."""
    (tmp_path / 'state.json').write_text(json.dumps({
        'format': persist.FORMAT, 'version': 2, 'stopped': True, 'latched_reason': 2 ** 70,
        'armed': True, 'assembly_mode_sign': 0, 'branch_pose': None}))
    m = driven()
    for _ in range(10):
        m.joints(q_of(HOME))
        m.pose(HOME)
        m.advance(DT)
    assert m.stop and len(m.status) == 10 and 'corrupt' in m.status[-1].reason_text


def test_a_fault_in_a_service_answers_refused_and_latches(driven) -> None:
    """Answer a reset or accept that fails inside with a refusal, and latch the stop."""
    m = driven(pose_source='encoders')
    encoders(m, [HOME] * 30)
    assert not m.stop
    m.node.core.reset = None                             # any bug inside the service
    response = m.reset()
    assert not response.success and 'internal error' in response.message
    assert m.stop and m.stops[-1] is True
    m.node.core.accept_assembly_mode = None
    response = m.accept_assembly_mode()
    assert not response.success and 'internal error' in response.message
