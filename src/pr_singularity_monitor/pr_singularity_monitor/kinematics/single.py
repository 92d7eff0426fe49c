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
Singularity indices of ONE pose in plain Python floats: the monitor's per-sample hot path.

Same closed form as Robot.indices (closed_form.indices_core with the math module), without
numpy's per-call overhead, which dominates for a single 4x4 problem. Tests hold it to
Robot.indices.
"""

from __future__ import annotations

import math
import typing

from .closed_form import indices_core
from .screws import PAIRS


class SingleIndices(typing.NamedTuple):
    q: tuple[float, float, float, float]
    det_jd: float
    det_jd_raw: float
    omega_deg: tuple[float, float, float, float, float, float]
    dominant_pair: tuple[int, int]
    omega_min_deg: float
    linear_gap: float
    w: tuple = ()          # 4 x (wx, wy, wz): unit OTS axes, sign of adj(dq/dX)'s columns
    v: tuple = ()          # 4 x (vx, vz): their linear parts at O_m (v_y = 0)
    x_dots: tuple = ()     # the columns of adj(dq/dX) they come from (for escape_q)


def _inverse_norm(n: float, scale: float) -> float:
    return math.nan if n <= 1e-12 * scale else 1.0 / n


class SinglePose:
    """Precomputed attachment points of one geometry; indices(x, z, theta, psi) per call."""

    def __init__(self, base_points: typing.Any, platform_points: typing.Any) -> None:
        self.base = [tuple(float(v) for v in row) for row in base_points]
        self.plat = [tuple(float(v) for v in row) for row in platform_points]

    def indices(self, x: float, z: float, theta: float, psi: float,
                legs: tuple[list, list] | None = None) -> SingleIndices:
        """legs: closed_form.leg_rows of this pose, when already computed (branch tracking)."""
        core = indices_core(math, self.base, self.plat, x, z, theta, psi, _inverse_norm, legs)
        omega = core.omega_deg
        best = min(range(6), key=lambda p: math.inf if math.isnan(omega[p]) else omega[p])
        i, j = PAIRS[best]
        s = -1.0 if core.dots[best] < 0 else 1.0
        (vix, viz), (vjx, vjz) = core.v[i], core.v[j]
        gap = math.hypot(vix - s * vjx, viz - s * vjz)
        return SingleIndices(core.q, core.det_jd, core.det_jd_raw, omega, (i + 1, j + 1),
                             omega[best], gap, core.w, core.v, core.x_dots)
