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
Closed-form gradient of the binding singularity index, in plain floats.

In plain floats because this is the monitor's hot path: the direction out of a singularity,
in actuator space.

With A = dq/dX (row i = grad of leg length q_i, eq. 14) and l_i(X) = (x, 0, z) + R p_i - b_i:
- the Hessian of q_i: H_i[j, k] = (dl/dX_j . dl/dX_k + l . d2l/dX_j dX_k - A_ij A_ik) / q_i,
  so (dA/dX_k)[i, j] = H_i[j, k];
- with u_i = column i of adj(A) (= det(A) X_dot_i): d det / dX = sum_i H_i u_i (Jacobi's
  formula), and d u_i / dX_k = (d det/dX_k u_i - sum_m u_m (H_m u_i)_k) / det, from
  d(A^-1) = -A^-1 dA A^-1;
- the OTS axis w_i = (sin(theta) psi_dot_i, theta_dot_i, cos(theta) psi_dot_i) (eq. 19), which
  also depends on theta itself, and Omega_ij = atan2(|w_i x w_j|, |w_i . w_j|);
- dr/dq = (dr/dX) A^-1 (dX/dq = A^-1), normalised: escape_q.
No finite differences here: tests hold it to central differences of the indices.
"""

from __future__ import annotations

import math
import typing

from .closed_form import adjugate
from .screws import PAIRS

SINGULAR_DET = 1e-9
"""|det(dq/dX)| below which dX/dq does not exist: escape_q is NaN."""
NAN4 = (math.nan,) * 4


class Escape(typing.NamedTuple):
    binding: str              # "det_jd" or "omega"
    ratio: float              # r = min(|det_jd| / det_jd_limit, Omega_min / omega_limit_deg)
    dr_dx: tuple              # (4,) dr / d(x, z, theta, psi)
    escape_q: tuple           # (4,) unit dr/dq; NaN where dq/dX is singular


def _legs(base: typing.Sequence, plat: typing.Sequence, x: float, z: float, theta: float,
          psi: float) -> tuple[list, list]:
    """Per leg: the row of A = dq/dX and the Hessian of q (16 floats, row-major)."""
    ct, st, cp, sp = math.cos(theta), math.sin(theta), math.cos(psi), math.sin(psi)
    rows, hessians = [], []
    for (bx, by, bz), (px, py, pz) in zip(base, plat):
        u = cp * px - sp * py                     # Rz p = (u, w, pz)
        w = sp * px + cp * py
        lx, ly, lz = x + ct * u + st * pz - bx, w - by, z - st * u + ct * pz - bz
        tx, tz = -st * u + ct * pz, -ct * u - st * pz            # dl/dtheta (y part 0)
        px_, py_, pz_ = -ct * w, u, st * w                        # dl/dpsi
        q = math.sqrt(lx * lx + ly * ly + lz * lz)
        iq = 1.0 / q
        a0, a1, a2, a3 = lx * iq, lz * iq, (lx * tx + lz * tz) * iq, \
            (lx * px_ + ly * py_ + lz * pz_) * iq
        s_tt = lx * (-ct * u - st * pz) + lz * (st * u - ct * pz)  # l . d2l/dtheta2
        s_tp = lx * st * w + lz * ct * w                           # l . d2l/dtheta dpsi
        s_pp = lx * (-ct * u) - ly * w + lz * st * u               # l . d2l/dpsi2
        # H = (dl_j . dl_k + l . d2l_jk - a_j a_k) / q; dl/dx = e_x, dl/dz = e_z
        h01, h02, h03 = -a0 * a1 * iq, (tx - a0 * a2) * iq, (px_ - a0 * a3) * iq
        h12, h13 = (tz - a1 * a2) * iq, (pz_ - a1 * a3) * iq
        h23 = (tx * px_ + tz * pz_ + s_tp - a2 * a3) * iq
        hessians.append(((1.0 - a0 * a0) * iq, h01, h02, h03,
                         h01, (1.0 - a1 * a1) * iq, h12, h13,
                         h02, h12, (tx * tx + tz * tz + s_tt - a2 * a2) * iq, h23,
                         h03, h13, h23, (px_ * px_ + py_ * py_ + pz_ * pz_ + s_pp - a3 * a3) * iq))
        rows.append((a0, a1, a2, a3))
    return rows, hessians


def _mat_vec(h: typing.Sequence[float], v: typing.Sequence[float]) -> tuple:
    """Multiply a symmetric 4x4 (row-major) by v."""
    v0, v1, v2, v3 = v
    return (h[0] * v0 + h[1] * v1 + h[2] * v2 + h[3] * v3,
            h[4] * v0 + h[5] * v1 + h[6] * v2 + h[7] * v3,
            h[8] * v0 + h[9] * v1 + h[10] * v2 + h[11] * v3,
            h[12] * v0 + h[13] * v1 + h[14] * v2 + h[15] * v3)


def escape(base: typing.Sequence, plat: typing.Sequence, pose: typing.Sequence[float],
           det_jd_limit: float, omega_limit_deg: float, known: typing.Any = None) -> Escape:
    """
    Return the binding relative index r at pose and its steepest unit actuator direction.

    The unit actuator direction is the one along which r grows fastest (NaN where dq/dX is
    singular or the binding Omega is 0).

    known: the SingleIndices of this very pose (det_jd, omega_deg, x_dots), when the caller has
    them: their adjugate and angles are then not computed again.
    """
    x, z, theta, psi = pose
    rows, hess = _legs(base, plat, x, z, theta, psi)
    ct, st = math.cos(theta), math.sin(theta)
    if known is not None and known.x_dots:
        det, cols = known.det_jd, known.x_dots
        angles = known.omega_deg
    else:
        det, cols = adjugate(rows)                   # cols[i] = u_i = det * X_dot_i
        angles = []
        for i, j in PAIRS:
            (ax, ay, az) = (st * cols[i][3], cols[i][2], ct * cols[i][3])
            (bx, by, bz) = (st * cols[j][3], cols[j][2], ct * cols[j][3])
            cx, cy, cz = ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx
            angles.append(math.degrees(math.atan2(math.sqrt(cx * cx + cy * cy + cz * cz),
                                                  abs(ax * bx + ay * by + az * bz))))
    best = min(range(6), key=lambda p: math.inf if math.isnan(angles[p]) else angles[p])
    omega = angles[best]
    r_det, r_om = abs(det) / det_jd_limit, omega / omega_limit_deg
    if not (math.isfinite(det) and abs(det) >= SINGULAR_DET):
        return Escape('det_jd', r_det, NAN4, NAN4)
    own = [_mat_vec(hess[m], cols[m]) for m in range(4)]
    d_det = [own[0][k] + own[1][k] + own[2][k] + own[3][k] for k in range(4)]
    if r_det <= r_om:
        sign = 1.0 if det > 0 else -1.0
        dr_dx = tuple(sign * v / det_jd_limit for v in d_det)
        return Escape('det_jd', r_det, dr_dx, _to_q(dr_dx, cols, det))
    i, j = PAIRS[best]
    du = {n: _d_column(n, cols, hess, d_det, det) for n in (i, j)}   # du[n][k] = (dth, dps)
    dw = {n: [(st * du[n][k][1] + (ct * cols[n][3] if k == 2 else 0.0), du[n][k][0],
               ct * du[n][k][1] - (st * cols[n][3] if k == 2 else 0.0)) for k in range(4)]
          for n in (i, j)}
    a = (st * cols[i][3], cols[i][2], ct * cols[i][3])
    b = (st * cols[j][3], cols[j][2], ct * cols[j][3])
    c = (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])
    d = a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
    nc = math.sqrt(c[0] * c[0] + c[1] * c[1] + c[2] * c[2])
    if nc == 0.0:
        return Escape('omega', r_om, NAN4, NAN4)
    s = -1.0 if d < 0 else 1.0
    dr = []
    for k in range(4):
        da, db = dw[i][k], dw[j][k]
        dc = (da[1] * b[2] - da[2] * b[1] + a[1] * db[2] - a[2] * db[1],
              da[2] * b[0] - da[0] * b[2] + a[2] * db[0] - a[0] * db[2],
              da[0] * b[1] - da[1] * b[0] + a[0] * db[1] - a[1] * db[0])
        dd = da[0] * b[0] + da[1] * b[1] + da[2] * b[2] + a[0] * db[0] + a[1] * db[1] \
            + a[2] * db[2]
        d_nc = (dc[0] * c[0] + dc[1] * c[1] + dc[2] * c[2]) / nc
        d_omega = math.degrees((abs(d) * d_nc - nc * s * dd) / (nc * nc + d * d))
        dr.append(d_omega / omega_limit_deg)
    return Escape('omega', r_om, tuple(dr), _to_q(dr, cols, det))


def _d_column(n: int, cols: typing.Sequence, hess: list, d_det: list, det: float) -> list:
    """
    Return d(theta_dot, psi_dot of u_n) / dX_k for k = 0..3.

    All that the OTS axis w_n needs: du_n / dX_k = (d_det_k u_n - sum_m u_m (H_m u_n)_k) / det.
    """
    h0, h1, h2, h3 = (_mat_vec(hess[m], cols[n]) for m in range(4))   # h_m[k] = (dA_k u_n)_m
    c0, c1, c2, c3 = cols
    t, p = cols[n][2], cols[n][3]
    return [((d_det[k] * t - c0[2] * h0[k] - c1[2] * h1[k] - c2[2] * h2[k] - c3[2] * h3[k])
             / det,
             (d_det[k] * p - c0[3] * h0[k] - c1[3] * h1[k] - c2[3] * h2[k] - c3[3] * h3[k])
             / det) for k in range(4)]


def _to_q(dr_dx: typing.Sequence[float], cols: typing.Sequence, det: float) -> tuple:
    """Return unit (dr/dX) A^-1 with A^-1 = adj(A) / det (column n of adj(A) is cols[n])."""
    g = [(dr_dx[0] * c[0] + dr_dx[1] * c[1] + dr_dx[2] * c[2] + dr_dx[3] * c[3]) / det
         for c in cols]
    n = math.sqrt(sum(v * v for v in g))
    if not (n > 0.0 and math.isfinite(n)):
        return NAN4
    return tuple(v / n for v in g)
