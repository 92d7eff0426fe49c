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
The builders' (Lab-Robotica-UPV/pr_4dof) conventions for their singularity topics, pure.

Interface facts read from their code (no code taken from it):
- `PROTS.ots_ang`: the six Omega in degrees, pairs 12 13 14 23 24 34, the acute angle between
  the OTS axes (an angle above 90 deg is folded to 180 - angle): our omega_deg as it is.
- `PROTS.ots`: a PRMat of rows = 6, cols = 4, one OTS per column (wx, wy, wz, vx, vy, vz) with
  |w| = 1 and vy = 0, written row-major (data[r * 4 + c] = OTS(r, c)).
- `PRFloatH` on `for_jac_det_*`: det of their `ForwardJacobian`, whose row i is d q_i / dX:
  our det_jd.
Their Newton solver leaves the sign of each OTS where it converged; ours is fixed: column i is
the platform twist produced by extending actuator i alone (q_i_dot > 0), so that it does not
flip from one sample to the next.
"""

from __future__ import annotations

import math
import typing

OTS_ROWS, OTS_COLS = 6, 4


def ots_row_major(w: typing.Sequence[typing.Sequence[float]],
                  v: typing.Sequence[typing.Sequence[float]], det_jd: float) -> list[float]:
    """
    Lay out the four OTS as the builders do: 24 floats, 6 x 4 row-major.

    w, v: SingleIndices.w / .v (the adjugate's columns normalised by |w|); dividing the
    adjugate by det_jd gives (dq/dX)^-1, whose column i is the twist of q_i_dot = 1, so the sign
    of det_jd orients every column that way.
    """
    s = -1.0 if det_jd < 0 else 1.0
    cols = [(s * wi[0], s * wi[1], s * wi[2], s * vi[0], 0.0, s * vi[1]) for wi, vi in zip(w, v)]
    return [cols[c][r] for r in range(OTS_ROWS) for c in range(OTS_COLS)]


def mocap_stamp(header_s: float, current_time_s: float) -> float:
    """
    Return the time of a PRMocap sample: header.stamp when set, else current_time.

    The builders' mocap node leaves header.stamp zero and fills only current_time (its publish
    time), so that one then. 0 when neither is set (the monitor rejects a zero stamp).
    """
    if header_s > 0.0:
        return header_s
    return current_time_s if current_time_s > 0.0 else 0.0


def forward_jacobian(base: typing.Sequence[typing.Sequence[float]],
                     plat: typing.Sequence[typing.Sequence[float]],
                     pose: typing.Sequence[float]) -> list[list[float]]:
    """
    Return dq/dX (4 x 4, row i = d q_i / d(x, z, theta, psi)) at one pose, plain floats.

    What the builders' for_jac node publishes as `for_jac`; base and plat are the attachment
    points (Geometry.base_points / platform_points, platform z = 0).
    """
    x, z, th, ps = pose
    ct, st, cp, sp = math.cos(th), math.sin(th), math.cos(ps), math.sin(ps)
    rows = []
    for (bx, by, bz), (px, py, _pz) in zip(base, plat):
        lx = x + ct * cp * px - ct * sp * py - bx
        ly = sp * px + cp * py - by
        lz = z - st * cp * px + st * sp * py - bz
        q = math.sqrt(lx * lx + ly * ly + lz * lz)
        d_th = lx * (-st * cp * px + st * sp * py) + lz * (-ct * cp * px + ct * sp * py)
        d_ps = (lx * (-ct * sp * px - ct * cp * py) + ly * (cp * px - sp * py)
                + lz * (st * sp * px + st * cp * py))
        rows.append([lx / q, lz / q, d_th / q, d_ps / q])
    return rows
