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
The singularity indices in closed form, written once for two number types.

`indices_core` takes a math-like module: `math` for one pose in plain floats (the monitor's hot
path, no numpy call overhead) or `numpy` for N poses elementwise (no per-pose loop, no (N, 4, 4)
temporaries). The formulas are those of Robot: legs and dq/dX from eq. (14), X_dot_i = column i
of adj(dq/dX) by Laplace expansion in 2x2 minors, OTS normalised by |w| (eq. 18), Omega as the
acute axis angle via atan2.
"""

from __future__ import annotations

import typing

from .screws import PAIRS


class Core(typing.NamedTuple):
    q: tuple                   # 4 leg lengths
    det_jd: typing.Any
    det_jd_raw: typing.Any
    omega_deg: tuple           # 6, PAIRS order
    dots: tuple                # 6, w_i . w_j
    w: tuple                   # 4 x (wx, wy, wz) unit OTS axes
    v: tuple                   # 4 x (vx, vz) normalised linear parts
    x_dots: tuple = ()         # 4 columns of adj(dq/dX): det_jd * X_dot_i (unnormalised)


def leg_rows(m: typing.Any, base: typing.Sequence[typing.Sequence[float]],
             plat: typing.Sequence[typing.Sequence[float]], x: typing.Any, z: typing.Any,
             theta: typing.Any, psi: typing.Any) -> tuple[list, list]:
    """
    Rows of dq/dX (eq. 14: d q_i / d(x, z, theta, psi)) and the leg lengths q_i.

    Shared by the indices and by Newton branch tracking (q(X) = q_measured).
    """
    ct, st, cp, sp = m.cos(theta), m.sin(theta), m.cos(psi), m.sin(psi)
    rows, qs = [], []
    for (bx, by, bz), (px, py, pz) in zip(base, plat):
        # R p, dR/dtheta p, dR/dpsi p with R = Ry(theta) Rz(psi), p = (px, py, pz)
        u = cp * px - sp * py                      # Rz p, x part
        w = sp * px + cp * py                      # Rz p, y part
        lx = x + ct * u + st * pz - bx
        ly = w - by
        lz = z - st * u + ct * pz - bz
        q = m.sqrt(lx * lx + ly * ly + lz * lz)
        g_th = lx * (-st * u + ct * pz) + lz * (-ct * u - st * pz)
        du, dw = -sp * px - cp * py, cp * px - sp * py
        g_ps = lx * ct * du + ly * dw - lz * st * du
        rows.append((lx / q, lz / q, g_th / q, g_ps / q))
        qs.append(q)
    return rows, qs


def adjugate(rows: typing.Sequence[typing.Sequence[typing.Any]]) -> tuple[typing.Any, tuple]:
    """
    det(A) and the columns of adj(A) of a 4x4 matrix by Laplace expansion in 2x2 minors.

    For A = dq/dX, column i of adj(A) is X_dot_i (the platform twist that moves actuator i
    alone), and A^-1 b = sum_i b_i * column_i / det(A): the Newton step of branch tracking.
    """
    (a00, a01, a02, a03), (a10, a11, a12, a13), (a20, a21, a22, a23), (a30, a31, a32, a33) = rows
    s0, s1, s2 = a00 * a11 - a10 * a01, a00 * a12 - a10 * a02, a00 * a13 - a10 * a03
    s3, s4, s5 = a01 * a12 - a11 * a02, a01 * a13 - a11 * a03, a02 * a13 - a12 * a03
    c5, c4, c3 = a22 * a33 - a32 * a23, a21 * a33 - a31 * a23, a21 * a32 - a31 * a22
    c2, c1, c0 = a20 * a33 - a30 * a23, a20 * a32 - a30 * a22, a20 * a31 - a30 * a21
    det = s0 * c5 - s1 * c4 + s2 * c3 + s3 * c2 - s4 * c1 + s5 * c0
    columns = (
        (a11 * c5 - a12 * c4 + a13 * c3, -a10 * c5 + a12 * c2 - a13 * c1,
         a10 * c4 - a11 * c2 + a13 * c0, -a10 * c3 + a11 * c1 - a12 * c0),
        (-a01 * c5 + a02 * c4 - a03 * c3, a00 * c5 - a02 * c2 + a03 * c1,
         -a00 * c4 + a01 * c2 - a03 * c0, a00 * c3 - a01 * c1 + a02 * c0),
        (a31 * s5 - a32 * s4 + a33 * s3, -a30 * s5 + a32 * s2 - a33 * s1,
         a30 * s4 - a31 * s2 + a33 * s0, -a30 * s3 + a31 * s1 - a32 * s0),
        (-a21 * s5 + a22 * s4 - a23 * s3, a20 * s5 - a22 * s2 + a23 * s1,
         -a20 * s4 + a21 * s2 - a23 * s0, a20 * s3 - a21 * s1 + a22 * s0),
    )
    return det, columns


def indices_core(m: typing.Any, base: typing.Sequence[typing.Sequence[float]],
                 plat: typing.Sequence[typing.Sequence[float]], x: typing.Any, z: typing.Any,
                 theta: typing.Any, psi: typing.Any,
                 inverse_norm: typing.Callable[[typing.Any, typing.Any], typing.Any],
                 legs: tuple[list, list] | None = None) -> Core:
    """
    Compute the indices for pose(s) (x, z, theta, psi); m is `math` or `numpy`.

    inverse_norm(n, scale) returns 1 / n, or NaN where the OTS has no screw axis (n ~ 0).
    legs: leg_rows() of this very pose when the caller has them already (branch tracking).
    """
    rows, qs = leg_rows(m, base, plat, x, z, theta, psi) if legs is None else legs
    ct, st = m.cos(theta), m.sin(theta)
    det_jd, x_dots = adjugate(rows)
    det_jd_raw = 16.0 * det_jd * qs[0] * qs[1] * qs[2] * qs[3]
    ws, vs = [], []
    # w = (st psd, thd, ct psd), |w|^2 = thd^2 + psd^2
    for xd, zd, thd, psd in x_dots:
        inv = inverse_norm(m.sqrt(thd * thd + psd * psd),
                           m.sqrt(xd * xd + zd * zd + thd * thd + psd * psd))
        ws.append((st * psd * inv, thd * inv, ct * psd * inv))
        vs.append((xd * inv, zd * inv))
    omega, dots = [], []
    for i, j in PAIRS:
        (ax, ay, az), (bx, by, bz) = ws[i], ws[j]
        dot = ax * bx + ay * by + az * bz
        cx, cy, cz = ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx
        omega.append(m.degrees(m.atan2(m.sqrt(cx * cx + cy * cy + cz * cz), abs(dot))))
        dots.append(dot)
    return Core(tuple(qs), det_jd, det_jd_raw, tuple(omega), tuple(dots), tuple(ws), tuple(vs),
                x_dots)
