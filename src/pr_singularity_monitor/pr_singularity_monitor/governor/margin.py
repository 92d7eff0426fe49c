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


def solve4(m: list, rhs: list) -> list | None:
    """
    Solve m y = b for each b in rhs (4x4, Gaussian elimination with partial pivoting).

    Plain floats in a fixed order of operations, the compiled core's own (governor.hpp): no
    LAPACK or BLAS kernel whose rounding differs by CPU. None if a pivot is exactly zero.
    """
    m = [list(row) for row in m]
    ys = [list(b) for b in rhs]
    for k in range(4):
        piv = k
        for i in range(k + 1, 4):
            if abs(m[i][k]) > abs(m[piv][k]):
                piv = i
        if m[piv][k] == 0.0:
            return None
        m[k], m[piv] = m[piv], m[k]
        for y in ys:
            y[k], y[piv] = y[piv], y[k]
        for i in range(k + 1, 4):
            f = m[i][k] / m[k][k]
            row_i, row_k = m[i], m[k]
            for j in range(k, 4):
                row_i[j] -= f * row_k[j]
            for y in ys:
                y[i] -= f * y[k]
    for y in ys:
        for k in (3, 2, 1, 0):
            acc = y[k]
            for j in range(k + 1, 4):
                acc -= m[k][j] * y[j]
            y[k] = acc / m[k][k]
    return ys


def local(kin: typing.Any, pose: typing.Sequence[float], limits: typing.Any,
          step: float) -> Local | None:
    """r_j and their gradients at pose; None where dq/dX is singular or an index not finite."""
    base = kin.indices(*pose)
    r0 = ratios(base, limits)
    if not all(v == v for v in r0):
        return None
    dr_dx = [[0.0] * 4 for _ in range(7)]
    a = [[0.0] * 4 for _ in range(4)]               # a[k][i] = dq_k / dX_i
    q0 = base.q
    for i in range(4):
        moved = list(pose)
        moved[i] += step
        ind = kin.indices(*moved)
        ri = ratios(ind, limits)
        for j in range(7):
            if math.isfinite(r0[j]):
                dr_dx[j][i] = (ri[j] - r0[j]) / step
        for k in range(4):
            a[k][i] = (ind.q[k] - q0[k]) / step
    a_t = [[a[k][r] for k in range(4)] for r in range(4)]
    dr_dq = solve4(a_t, dr_dx)                      # dr/dq A = dr/dX: A^T (dr/dq)^T = (dr/dX)^T
    if dr_dq is None or not all(math.isfinite(v) for row in dr_dq for v in row):
        return None
    return Local(r0, np.array(dr_dq), np.array(dr_dx))


def margins(loc: Local, config: GovernorConfig, error_q: typing.Sequence[float],
            velocity_q: typing.Sequence[float]) -> np.ndarray:
    """m_j (7,) for the indices at loc (see the module docstring), in governor.hpp's order."""
    deg = math.radians(config.noise_deg)
    s_x = (config.noise_m, config.noise_m, deg, deg)
    e, u = [float(v) for v in error_q], [float(v) for v in velocity_q]
    speed = max(abs(v) for v in u)
    kn2, kc2 = config.k_noise * config.k_noise, config.k_clearance * config.k_clearance
    out = []
    for gx, gq in zip(loc.dr_dx.tolist(), loc.dr_dq.tolist()):
        sx = sq = track = dot = 0.0
        for i in range(4):
            ex, eq = gx[i] * s_x[i], gq[i] * config.clearance_sigma_m
            sx += ex * ex
            sq += eq * eq
            t = -gq[i] * e[i]
            track += t if t > 0.0 else 0.0
            dot += gq[i] * u[i]
        noise = math.sqrt(kn2 * sx + kc2 * sq)
        neg = -dot
        brake = (neg if neg > 0.0 else 0.0) * speed / (2.0 * config.max_accel_m_s2)
        nt = noise + track
        out.append((nt if nt > config.margin_floor else config.margin_floor) + brake)
    return np.array(out)
