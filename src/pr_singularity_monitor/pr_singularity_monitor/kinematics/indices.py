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

"""The record of singularity indices and the pose classification with its tolerances."""

from __future__ import annotations

import enum
import typing

import numpy as np

TYPE2_DET_TOL = 1e-4
"""|det_jd| (m^2) at or below which a pose is called a Type II singularity."""

AC_OMEGA_TOL_DEG = 0.1
"""Omega_min (deg) at or below which two OTS axes are called parallel (AC point if det is
not ~0)."""

AC_LINEAR_GAP_TOL = 1e-3
"""Linear gap (m/rad) above which the parallel pair's OTS differ, as an AC point requires."""

PAPER_DET_JD_LIMIT = 0.015
"""The paper's calibrated |J_D| limit (sec. 4.2, Table 5), m^2, for the Table 1 build only."""

PAPER_OMEGA_LIMIT_DEG = 1.80
"""The paper's calibrated Omega_3,4 limit in degrees (sec. 4.2, Table 5)."""


class Classification(str, enum.Enum):
    """Where a pose stands with respect to Type II singularities."""

    REGULAR = 'regular'
    NEAR_TYPE2 = 'near_type2'
    TYPE2 = 'type2'
    AC_POINT = 'ac_point'


class Indices(typing.NamedTuple):
    """Singularity indices of N poses (all arrays lead with N)."""

    pose: np.ndarray           # (N, 4) x_m (m), z_m (m), theta (rad), psi (rad)
    q: np.ndarray              # (N, 4) actuator lengths q13, q23, q33, q42 (m)
    det_jd: np.ndarray         # (N,) det(dq/dX), signed, m^2 (angle columns are m/rad)
    det_jd_raw: np.ndarray     # (N,) det(J_D) of eq. (16), signed, SI units
    omega_deg: np.ndarray      # (N, 6) Omega_ij in pair order 12, 13, 14, 23, 24, 34 (deg)
    dominant_pair: np.ndarray  # (N, 2) 1-based limbs of the smallest Omega
    omega_min_deg: np.ndarray  # (N,) smallest Omega (deg)
    linear_gap: np.ndarray     # (N,) |v*_i - v*_j| of the dominant pair (m/rad)
    ots_w: np.ndarray | None   # (N, 4, 3) unit OTS axes (None with screws=False)
    ots_v: np.ndarray | None   # (N, 4, 3) OTS linear parts at O_m (None with screws=False)


def classify(
    ind: Indices,
    *,
    det_jd_limit: float = PAPER_DET_JD_LIMIT,
    omega_limit_deg: float = PAPER_OMEGA_LIMIT_DEG,
) -> list[Classification]:
    """
    Classify each pose, first match wins.

    - type2: |det_jd| <= TYPE2_DET_TOL (then Omega -> 0 and the linear parts agree).
    - ac_point: Omega_min <= AC_OMEGA_TOL_DEG, |det_jd| above TYPE2_DET_TOL and the dominant
      pair's linear gap above AC_LINEAR_GAP_TOL (paper sec. 3.6).
    - near_type2: |det_jd| < det_jd_limit or Omega_min < omega_limit_deg (default: the paper's).
    - regular: otherwise. A pose whose indices are not finite is never regular: it is type2.
    """
    det = np.abs(ind.det_jd)
    om = ind.omega_min_deg
    out = []
    for d, o, gap in zip(det, om, ind.linear_gap):
        if not (np.isfinite(d) and np.isfinite(o)) or d <= TYPE2_DET_TOL:
            out.append(Classification.TYPE2)
        elif o <= AC_OMEGA_TOL_DEG and gap > AC_LINEAR_GAP_TOL:
            out.append(Classification.AC_POINT)
        elif d < det_jd_limit or o < omega_limit_deg:
            out.append(Classification.NEAR_TYPE2)
        else:
            out.append(Classification.REGULAR)
    return out
