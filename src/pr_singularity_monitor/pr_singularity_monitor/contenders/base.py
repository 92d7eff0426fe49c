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

"""The contender interface: reference samples and measurements in, commands out."""

from __future__ import annotations

import math
import typing

import numpy as np

from ..monitoring.decision import judged_omega, Limits


class RefSample(typing.NamedTuple):
    """One reference row as the generator publishes it (their RefPose: q and X)."""

    k: int                 # row number (0-based)
    t: float               # its tick (s)
    q: tuple               # actuator lengths (m)
    pose: tuple            # x, z, theta, psi (m, rad)
    last: bool             # the reference's last row


class Command(typing.NamedTuple):
    q: tuple               # the lengths given to the controller (m)
    mode: str              # what the contender is doing (for the record)
    progress: float        # the reference row the command stands for (completion)


class Context(typing.NamedTuple):
    """What a contender may know of the build: kinematics, limits, strokes."""

    robot: typing.Any      # kinematics.Robot
    kin: typing.Any        # monitoring.arithmetic: indices(x, z, theta, psi) and track(...)
    limits: Limits         # the monitor's limits (the session's)
    q_min: tuple
    q_max: tuple


class Contender(typing.Protocol):
    name: str

    def step(self, ref: RefSample, meas: typing.Any) -> Command:
        """Return this tick's command from the reference sample and the latest measurement."""


def ratio(ind: typing.Any, limits: Limits) -> float:
    """Return r = min(|det_jd| / limit, Omega_ij / limit_ij, judged pairs); r <= 1 stops."""
    r_om = judged_omega(ind.omega_deg, limits)[2]
    r = min(abs(ind.det_jd) / limits.det_jd_limit, r_om)
    return r if math.isfinite(r) else math.nan


class PassThrough:
    """`none`: the reference as it is."""

    name = 'none'

    def __init__(self, ctx: Context) -> None:
        self.ctx = ctx

    def step(self, ref: RefSample, meas: typing.Any) -> Command:
        return Command(ref.q, 'following', float(ref.k))


def as_tuple(q: typing.Any) -> tuple:
    return tuple(float(v) for v in np.asarray(q).tolist())
