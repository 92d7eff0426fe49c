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
The evader contender against the facts of the builders' SingEvader (governor-facts.md).

A stub kinematics makes every rule observable: the forward kinematics of q is q itself, and
the six Omega (and det) are functions the test chooses, so each assertion is about the rule
(trigger, pair, candidate order, strokes, staleness, return), not about the robot.
"""

from __future__ import annotations

import typing

from pr_singularity_monitor.contenders import Context, RefSample
from pr_singularity_monitor.contenders.evader import Evader, STEP_M, STROKES_3UPS
from pr_singularity_monitor.monitoring.decision import Limits
import pytest

Q0 = (0.75, 0.75, 0.75, 0.65)          # inside the 3UPS strokes


class Ind(typing.NamedTuple):
    det_jd: float
    omega_deg: tuple


class Tracked(typing.NamedTuple):
    pose: tuple


class StubKin:
    """Pose = q; indices from a function of the pose (the 'measured' one may be forced)."""

    def __init__(self, omega: typing.Callable[[tuple], tuple], det: float = 1.0) -> None:
        self.omega, self.det = omega, det

    def track(self, start: tuple, q: typing.Sequence[float], iterations: int) -> Tracked:
        return Tracked(tuple(q))

    def indices(self, x: float, z: float, theta: float, psi: float) -> Ind:
        return Ind(self.det, self.omega((x, z, theta, psi)))


class Meas(typing.NamedTuple):
    pose: tuple


def make(omega: typing.Callable, det: float = 1.0, limits: Limits = Limits()) -> Evader:
    ctx = Context(None, StubKin(omega, det), limits, (0.4,) * 4, (1.2,) * 4)
    return Evader(ctx, omega_limit_deg=2.0, det_jd_limit=0.015)


def ref(k: int, q: tuple = Q0) -> RefSample:
    return RefSample(k, k * 0.01, q, q, False)


def safe(_: tuple) -> tuple:
    return (10.0,) * 6


def test_nothing_changes_while_the_measured_robot_is_safe() -> None:
    ev = make(safe)
    for k in range(5):
        cmd = ev.step(ref(k), Meas(Q0))
        assert cmd.q == Q0
    assert ev.vc == [0, 0, 0, 0]


def test_the_trigger_is_strict_and_one_sample_late() -> None:
    """Omega exactly at 2.0 does not trigger; below it does, on the NEXT sample."""
    at = make(lambda p: (5, 5, 5, 5, 5, 2.0))
    for k in range(3):
        assert at.step(ref(k), Meas(Q0)).q == Q0
    below = make(lambda p: (5, 5, 5, 5, 5, 1.999))
    first = below.step(ref(0), Meas(Q0))
    assert first.mode == 'waiting' and first.q == Q0      # nothing until every input arrived
    second = below.step(ref(1), Meas(Q0))                 # judges sample 0's indices
    assert second.q != Q0 and second.mode == 'evading'


def test_the_pair_of_the_least_omega_and_the_best_move_are_taken() -> None:
    """Pair 34 binds; the candidate that raises Omega_34 most is (-,+): q33 down, q42 up."""
    def omega(p: tuple) -> tuple:
        return (5, 5, 5, 5, 5, 1.0 + 1000 * ((Q0[2] - p[2]) + (p[3] - Q0[3])))
    ev = make(omega)
    ev.step(ref(0), Meas(Q0))
    cmd = ev.step(ref(1), Meas(Q0))
    assert ev.vc == [0, 0, -1, 1]
    assert cmd.q == pytest.approx((Q0[0], Q0[1], Q0[2] - STEP_M, Q0[3] + STEP_M), abs=1e-15)


def test_ties_go_to_the_first_move_and_det_alone_still_picks_the_least_omega_pair() -> None:
    """With det below its limit and every Omega above, the pair is the least Omega (13)."""
    ev = make(lambda p: (9, 3, 9, 9, 9, 9), det=0.001)
    ev.step(ref(0), Meas(Q0))
    ev.step(ref(1), Meas(Q0))
    assert ev.vc == [1, 0, 1, 0]            # all candidates score the same: the first, (+,+)


def test_all_candidates_past_the_strokes_still_step_plus_plus() -> None:
    """Their strokes only filter: all infeasible scores 0 everywhere and (+,+) is applied."""
    high = (STROKES_3UPS[1][0] + 0.01, 0.75, 0.75, STROKES_3UPS[1][3] + 0.01)
    ev = make(lambda p: (5, 5, 1.0, 5, 5, 5))     # pair 14 binds
    ev.step(ref(0, high), Meas(high))
    cmd = ev.step(ref(1, high), Meas(high))
    assert ev.vc == [1, 0, 0, 1]
    assert cmd.q[0] > STROKES_3UPS[1][0]          # pushed further past the stroke


def test_the_return_waits_for_a_safe_reference_and_reduces_the_largest_offset() -> None:
    state = {'unsafe': True}

    def omega(p: tuple) -> tuple:
        return (5, 5, 5, 5, 5, 1.0 if state['unsafe'] else 5.0)
    ev = make(omega)
    for k in range(4):                             # three evading steps on pair 34
        ev.step(ref(k), Meas(Q0))
    assert abs(ev.vc[2]) + abs(ev.vc[3]) == 6
    state['unsafe'] = False
    ev.step(ref(4), Meas(Q0))                      # sees sample 3's (unsafe) indices: evades
    before = abs(ev.vc[2]) + abs(ev.vc[3])
    cmd = ev.step(ref(5), Meas(Q0))
    assert cmd.mode == 'returning'
    assert abs(ev.vc[2]) + abs(ev.vc[3]) == before - 2
    for k in range(6, 20):
        ev.step(ref(k), Meas(Q0))
    assert ev.vc == [0, 0, 0, 0] and ev.step(ref(20), Meas(Q0)).q == Q0


def test_pairs_the_limits_leave_out_are_not_watched() -> None:
    """robot_5p style: pair 14 not judged (0), its Omega ~0 never triggers the evader."""
    limits = Limits(omega_limits_deg=(1.8, 1.8, 0.0, 1.8, 1.8, 1.8))
    ev = make(lambda p: (5, 5, 0.01, 5, 5, 5), limits=limits)
    for k in range(4):
        assert ev.step(ref(k), Meas(Q0)).q == Q0
