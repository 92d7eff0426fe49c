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
`evader`: the builders' SingEvader, re-implemented from its documented behaviour.

From sing_evader.cpp and pr_singularity.cpp (CalculateQindModEvader, PosiblesAngOTS) of
Lab-Robotica-UPV/pr_4dof at ccc09bb, read for facts (no code copied): an integer offset vc per
actuator, never reset; the command is q_ref + d vc with d = 0.02 ts = 0.2 mm.
- Trigger (strict, no hysteresis): the MEASURED min Omega < lmin_Ang_OTS or |det| < lmin_FJac.
  Then the pair of the minimum measured Omega (first on ties, even when det triggered); the 8
  unit moves (+,+) (-,-) (+,-) (-,+) (+,0) (-,0) (0,+) (0,-) of that pair, each scored by the
  pair's Omega at the forward kinematics of (q_ref + d vc) + d move seeded by the measured pose,
  0 when the candidate is not strictly inside the 3UPS strokes; the first best is ALWAYS taken
  (all infeasible: (+,+)).
- Return: when not triggered and the unmodified REFERENCE is safe and vc != 0, on the pair with
  the largest |vc_i| + |vc_j| (first max), among the moves that reduce that sum, the one with
  the highest Omega of that pair.
- Inputs one sample stale: the indices of the measured pose and of the reference come from the
  previous tick (their index nodes run beside it, with no synchronisation).
Left out: their passive-joint check, which never binds (radians compared with degrees), and
the Newton iterations of the OTS, replaced by the closed form (the same Omega when converged).
Pairs the session's limits do not judge (0) are left out of the trigger and of the pair choice:
as deployed the evader is off where the builders leave pairs out (robot_5p: limits 0 / 0).
"""

from __future__ import annotations

import math
import typing

from .base import Command, Context, RefSample

STEP_M = 0.02 * 0.01                  # des_qind = 0.02 ts
MOVES = ((1, 1), (-1, -1), (1, -1), (-1, 1), (1, 0), (-1, 0), (0, 1), (0, -1))
PAIRS = ((0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3))
STROKES_3UPS = ((0.6537, 0.6474, 0.6502, 0.549), (0.9337, 0.9274, 0.9302, 0.8290))
"""pr_limits.cpp LimActuators: the 3UPS strokes, whatever the build."""
FK_ITERATIONS = 30                    # their iter_fk


class Evader:
    """SingEvader: reactive 0.2 mm steps of one pair's actuators."""

    name = 'evader'

    def __init__(self, ctx: Context, omega_limit_deg: float = 2.0,
                 det_jd_limit: float = 0.015) -> None:
        self.ctx = ctx
        self.omega_limit = omega_limit_deg
        self.det_limit = det_jd_limit
        self.pairs = [p for p, lim in enumerate(ctx.limits.pair_limits) if lim > 0.0]
        self.vc = [0, 0, 0, 0]
        self.seen: tuple | None = None      # (measured indices, reference indices, x_meas)
        self.steps = 0

    def _min_omega(self, ind: typing.Any) -> tuple[float, int]:
        best, at = math.inf, self.pairs[0]
        for p in self.pairs:                 # first on ties: strict <
            if ind.omega_deg[p] < best:
                best, at = ind.omega_deg[p], p
        return best, at

    def _unsafe(self, ind: typing.Any) -> bool:
        omega, _ = self._min_omega(ind)
        return omega < self.omega_limit or abs(ind.det_jd) < self.det_limit \
            or not math.isfinite(omega)

    def _score(self, q: list, x_meas: tuple, pair: int) -> float:
        lo, hi = STROKES_3UPS
        if not all(lo[i] < q[i] < hi[i] for i in range(4)):
            return 0.0
        pose = self.ctx.kin.track(x_meas, q, FK_ITERATIONS).pose
        value = self.ctx.kin.indices(*pose).omega_deg[pair]
        return value if math.isfinite(value) else 0.0

    def _best(self, base: list, x_meas: tuple, pair: int,
              moves: typing.Sequence[tuple[int, int]]) -> tuple[int, int]:
        i, j = PAIRS[pair]
        best, choice = -math.inf, moves[0]
        for move in moves:
            cand = list(base)
            cand[i] += STEP_M * move[0]
            cand[j] += STEP_M * move[1]
            score = self._score(cand, x_meas, pair)
            if score > best:                 # the first best on ties
                best, choice = score, move
        return choice

    def step(self, ref: RefSample, meas: typing.Any) -> Command:
        seen, mode = self.seen, 'offset' if any(self.vc) else 'following'
        if meas is not None and meas.pose is not None:
            kin = self.ctx.kin
            self.seen = (kin.indices(*meas.pose), kin.indices(*ref.pose), meas.pose)
        if seen is None:                      # not every input has arrived once
            return Command(ref.q, 'waiting', float(ref.k))
        measured, reference, x_meas = seen
        base = [ref.q[i] + STEP_M * self.vc[i] for i in range(4)]
        if self._unsafe(measured):
            _, pair = self._min_omega(measured)
            move = self._best(base, x_meas, pair, MOVES)
            i, j = PAIRS[pair]
            self.vc[i] += move[0]
            self.vc[j] += move[1]
            self.steps += 1
            mode = 'evading'
        elif not self._unsafe(reference) and any(self.vc):
            sums = [abs(self.vc[a]) + abs(self.vc[b]) for a, b in PAIRS]
            pair = max(range(6), key=lambda p: (sums[p], -p))
            i, j = PAIRS[pair]
            reducing = [m for m in MOVES
                        if abs(self.vc[i] + m[0]) + abs(self.vc[j] + m[1]) < sums[pair]]
            move = self._best(base, x_meas, pair, reducing)
            self.vc[i] += move[0]
            self.vc[j] += move[1]
            mode = 'returning'
        q = tuple(ref.q[i] + STEP_M * self.vc[i] for i in range(4))
        return Command(q, mode, float(ref.k))

    @property
    def sing_pin(self) -> bool:
        """Their sing_pin: the (stale) reference pose is safe."""
        return self.seen is not None and not self._unsafe(self.seen[1])
