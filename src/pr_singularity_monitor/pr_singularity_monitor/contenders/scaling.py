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
`scaling`: MoveIt Servo's singularity scaling applied to the reference's progress.

MoveIt Servo (moveit_servo utils/common.cpp, velocityScalingFactorForSingularity) scales the
commanded velocity by 1 - (k - lower) / (upper - lower) while the Jacobian's condition number k
is between lower (17) and upper, upper being the hard stop (30) when moving towards the
singularity and lower + 2 (hard - lower) when leaving; above upper it halts. Here k is mapped
to c = 30 / r (r = the monitor's relative index, 1 at the limit): the same thresholds put the
slow-down at r = 30/17 = 1.76 and the halt at r = 1 when approaching (r = 0.70 leaving). The
scale multiplies the reference's progress (rows per tick); the command is the reference
interpolated at that progress, so the path is the reference's, only slower, and a reference
that passes the limit halts there. r is the measured pose's (MoveIt scales on the current
state); "towards" is the reference's own r falling ahead of the progress.
"""

from __future__ import annotations

import math
import typing

import numpy as np

from .base import Command, Context, ratio, RefSample

LOWER = 17.0          # MoveIt Servo lower_singularity_threshold
HARD_STOP = 30.0      # hard_stop_singularity_threshold
LEAVING = 2.0         # leaving_singularity_threshold_multiplier


def moveit_scale(c: float, towards: bool) -> float:
    """Return MoveIt Servo's velocity scale for condition number c (NaN: halt)."""
    if not math.isfinite(c):
        return 0.0
    upper = HARD_STOP if towards else LOWER + (HARD_STOP - LOWER) * LEAVING
    if c <= LOWER:
        return 1.0
    if c < upper:
        return 1.0 - (c - LOWER) / (upper - LOWER)
    return 0.0


class Scaling:
    """The reference slowed (never reshaped) by MoveIt Servo's singularity scale."""

    name = 'scaling'

    def __init__(self, ctx: Context) -> None:
        self.ctx = ctx
        self.q: list[tuple] = []
        self.r: list[float] = []
        self.progress = 0.0
        self.scale = 1.0

    def _r_of(self, pose: typing.Sequence[float]) -> float:
        return ratio(self.ctx.kin.indices(*pose), self.ctx.limits)

    def step(self, ref: RefSample, meas: typing.Any) -> Command:
        self.q.append(ref.q)
        self.r.append(self._r_of(ref.pose))
        if meas is None or meas.pose is None:
            self.scale = 0.0                      # no state yet: MoveIt does not move
        else:
            r = self._r_of(meas.pose)
            c = HARD_STOP / r if r > 0 else math.inf
            k = int(self.progress)
            ahead = min(k + 1, len(self.r) - 1)
            towards = self.r[ahead] < self.r[k] if math.isfinite(self.r[ahead]) else True
            self.scale = moveit_scale(c, towards)
        self.progress = min(self.progress + self.scale, float(len(self.q) - 1))
        k = int(self.progress)
        frac = self.progress - k
        q = np.asarray(self.q[k]) if frac == 0.0 else \
            (1.0 - frac) * np.asarray(self.q[k]) + frac * np.asarray(self.q[k + 1])
        mode = 'following' if self.scale >= 1.0 else 'halted' if self.scale == 0.0 \
            else 'slowing'
        return Command(tuple(q.tolist()), mode, self.progress)
