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
Per-index ratios, their gradients, and the safety margin the governor keeps.

r_j is one index over its limit: |det_jd| / det_jd_limit and Omega_ij / limit_ij for every
judged pair; the monitor stops when any r_j <= 1 (strictly: below 1). Gradients come from
forward differences of the closed form in pose space (4 evaluations, which also give
A = dq/dX), mapped to actuator space by dr/dq = (dr/dX) A^-1. The margin of index j:

    m_j = max(margin_floor, noise_j + track_j) + brake_j
    noise_j^2 = k_noise^2 sum_i (dr_j/dX_i s_i)^2 + k_clearance^2 sum_i (dr_j/dq_i s_play)^2
    track_j  = sum_i max(0, -dr_j/dq_i e_i)     e = q_encoders - q_command (box worst case)
    brake_j  = max(0, -dr_j/dq . u) |u|_max / (2 a_max)    u = the command's velocity

track_j is the explicit reference governor's dynamic margin for decoupled, monotone actuator
loops: the robot is somewhere in the box between where it is and where it is commanded, and
only the components of the error that lower r_j count. brake_j is what r_j loses while the
command brakes to rest at max_accel: the governor acts before the limit, not at it.
"""

from __future__ import annotations

import math
import typing

import numpy as np

from .config import GovernorConfig

INDEX_LABELS = ('det_jd', 'omega_12', 'omega_13', 'omega_14', 'omega_23', 'omega_24',
                'omega_34')


def ratios(ind: typing.Any, limits: typing.Any) -> list[float]:
    """Return the seven r_j of one pose (inf for a pair not judged, nan for a non-finite index)."""
    out = [abs(ind.det_jd) / limits.det_jd_limit]
    for value, lim in zip(ind.omega_deg, limits.pair_limits):
        out.append(math.inf if lim == 0.0 else value / lim)
    return [v if v == v else math.nan for v in out]


class Local(typing.NamedTuple):
    """The indices of one pose and what the governor needs around it."""

    r: list               # the seven r_j
    dr_dq: np.ndarray     # (7, 4); rows of unjudged pairs are 0
    dr_dx: np.ndarray     # (7, 4)


def local(kin: typing.Any, pose: typing.Sequence[float], limits: typing.Any,
          step: float) -> Local | None:
    """r_j and their gradients at pose; None where dq/dX is singular or an index not finite."""
    base = kin.indices(*pose)
    r0 = ratios(base, limits)
    if not all(v == v for v in r0):
        return None
    dr_dx = np.zeros((7, 4))
    a = np.zeros((4, 4))
    q0 = np.array(base.q)
    for i in range(4):
        moved = list(pose)
        moved[i] += step
        ind = kin.indices(*moved)
        ri = ratios(ind, limits)
        for j in range(7):
            if math.isfinite(r0[j]):
                dr_dx[j, i] = (ri[j] - r0[j]) / step
        a[:, i] = (np.array(ind.q) - q0) / step
    try:
        dr_dq = np.linalg.solve(a.T, dr_dx.T).T       # dr/dq = dr/dX A^-1
    except np.linalg.LinAlgError:
        return None
    if not np.all(np.isfinite(dr_dq)):
        return None
    return Local(r0, dr_dq, dr_dx)


def margins(loc: Local, config: GovernorConfig, error_q: np.ndarray,
            velocity_q: np.ndarray) -> np.ndarray:
    """m_j (7,) for the indices at loc (see the module docstring)."""
    s_x = np.array([config.noise_m, config.noise_m, math.radians(config.noise_deg),
                    math.radians(config.noise_deg)])
    noise = np.sqrt(config.k_noise ** 2 * np.sum((loc.dr_dx * s_x) ** 2, axis=1)
                    + config.k_clearance ** 2
                    * np.sum((loc.dr_dq * config.clearance_sigma_m) ** 2, axis=1))
    track = np.sum(np.maximum(0.0, -loc.dr_dq * error_q[None, :]), axis=1)
    speed = float(np.max(np.abs(velocity_q)))
    brake = np.maximum(0.0, -(loc.dr_dq @ velocity_q)) * speed / (2.0 * config.max_accel_m_s2)
    return np.maximum(config.margin_floor, noise + track) + brake
