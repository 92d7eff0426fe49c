"""Singularity indices of ONE pose in plain Python floats: the monitor's per-sample hot path.

Same closed form as Robot.indices (adjugate of dq/dX, acute axis angles) without numpy's
per-call overhead, which dominates for a single 4x4 problem. Tests hold it to Robot.indices.
"""

from __future__ import annotations

import math
import typing

from .screws import PAIRS


class SingleIndices(typing.NamedTuple):
    q: tuple[float, float, float, float]
    det_jd: float
    det_jd_raw: float
    omega_deg: tuple[float, float, float, float, float, float]
    dominant_pair: tuple[int, int]
    omega_min_deg: float
    linear_gap: float


class SinglePose:
    """Precomputed attachment points of one geometry; indices(x, z, theta, psi) per call."""

    def __init__(self, base_points: typing.Any, platform_points: typing.Any) -> None:
        self.base = [tuple(float(v) for v in row) for row in base_points]
        self.plat = [tuple(float(v) for v in row) for row in platform_points]

    def indices(self, x: float, z: float, theta: float, psi: float) -> SingleIndices:
        ct, st, cp, sp = math.cos(theta), math.sin(theta), math.cos(psi), math.sin(psi)
        r = ((ct * cp, -ct * sp, st), (sp, cp, 0.0), (-st * cp, st * sp, ct))
        dth = ((-st * cp, st * sp, ct), (0.0, 0.0, 0.0), (-ct * cp, ct * sp, -st))
        dps = ((-ct * sp, -ct * cp, 0.0), (cp, -sp, 0.0), (st * sp, st * cp, 0.0))
        rows, qs = [], []
        for (bx, by, bz), (px, py, pz) in zip(self.base, self.plat):
            lx = x + r[0][0] * px + r[0][1] * py + r[0][2] * pz - bx
            ly = r[1][0] * px + r[1][1] * py + r[1][2] * pz - by
            lz = z + r[2][0] * px + r[2][1] * py + r[2][2] * pz - bz
            q = math.sqrt(lx * lx + ly * ly + lz * lz)
            g_th = (lx * (dth[0][0] * px + dth[0][1] * py + dth[0][2] * pz)
                    + lz * (dth[2][0] * px + dth[2][1] * py + dth[2][2] * pz))
            g_ps = (lx * (dps[0][0] * px + dps[0][1] * py)
                    + ly * (dps[1][0] * px + dps[1][1] * py)
                    + lz * (dps[2][0] * px + dps[2][1] * py))
            rows.append((lx, lz, g_th, g_ps, q))
            qs.append(q)
        (a00, a01, a02, a03), (a10, a11, a12, a13), (a20, a21, a22, a23), (a30, a31, a32, a33) = (
            (lx / q, lz / q, g_th / q, g_ps / q) for lx, lz, g_th, g_ps, q in rows)
        # Adjugate by 2x2 minors (Laplace expansion): column i of adj(A) is X_dot_i.
        s0, s1, s2 = a00 * a11 - a10 * a01, a00 * a12 - a10 * a02, a00 * a13 - a10 * a03
        s3, s4, s5 = a01 * a12 - a11 * a02, a01 * a13 - a11 * a03, a02 * a13 - a12 * a03
        c5, c4, c3 = a22 * a33 - a32 * a23, a21 * a33 - a31 * a23, a21 * a32 - a31 * a22
        c2, c1, c0 = a20 * a33 - a30 * a23, a20 * a32 - a30 * a22, a20 * a31 - a30 * a21
        det_jd = s0 * c5 - s1 * c4 + s2 * c3 + s3 * c2 - s4 * c1 + s5 * c0
        det_jd_raw = 16.0 * det_jd * qs[0] * qs[1] * qs[2] * qs[3]
        x_dots = (
            (a11 * c5 - a12 * c4 + a13 * c3, -a10 * c5 + a12 * c2 - a13 * c1,
             a10 * c4 - a11 * c2 + a13 * c0, -a10 * c3 + a11 * c1 - a12 * c0),
            (-a01 * c5 + a02 * c4 - a03 * c3, a00 * c5 - a02 * c2 + a03 * c1,
             -a00 * c4 + a01 * c2 - a03 * c0, a00 * c3 - a01 * c1 + a02 * c0),
            (a31 * s5 - a32 * s4 + a33 * s3, -a30 * s5 + a32 * s2 - a33 * s1,
             a30 * s4 - a31 * s2 + a33 * s0, -a30 * s3 + a31 * s1 - a32 * s0),
            (-a21 * s5 + a22 * s4 - a23 * s3, a20 * s5 - a22 * s2 + a23 * s1,
             -a20 * s4 + a21 * s2 - a23 * s0, a20 * s3 - a21 * s1 + a22 * s0),
        )
        w, v = [], []
        for xd, zd, thd, psd in x_dots:
            wx, wy, wz = st * psd, thd, ct * psd
            n = math.sqrt(wx * wx + wy * wy + wz * wz)
            if n <= 1e-12 * math.sqrt(xd * xd + zd * zd + thd * thd + psd * psd):
                w.append((math.nan,) * 3)
                v.append((math.nan,) * 3)
            else:
                w.append((wx / n, wy / n, wz / n))
                v.append((xd / n, 0.0, zd / n))
        omega, dots = [], []
        for i, j in PAIRS:
            wi, wj = w[i], w[j]
            dot = wi[0] * wj[0] + wi[1] * wj[1] + wi[2] * wj[2]
            cx = wi[1] * wj[2] - wi[2] * wj[1]
            cy = wi[2] * wj[0] - wi[0] * wj[2]
            cz = wi[0] * wj[1] - wi[1] * wj[0]
            omega.append(math.degrees(math.atan2(math.sqrt(cx * cx + cy * cy + cz * cz), abs(dot))))
            dots.append(dot)
        best = min(range(6), key=lambda p: math.inf if math.isnan(omega[p]) else omega[p])
        i, j = PAIRS[best]
        s = -1.0 if dots[best] < 0 else 1.0
        gap = math.sqrt(sum((v[i][k] - s * v[j][k]) ** 2 for k in range(3)))
        return SingleIndices(tuple(qs), det_jd, det_jd_raw, tuple(omega), (i + 1, j + 1),
                             omega[best], gap)
