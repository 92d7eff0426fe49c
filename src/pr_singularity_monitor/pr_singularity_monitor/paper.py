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
Numbers published in the paper, for checks and reports (never used to compute a result).

End poses of Tables 3 and 4 (x_m m, z_m m, theta deg, psi deg); theoretical |J_D| and
Omega_3,4 minima of Table 6 (VT) and the Omega values sec. 3.6 gives for the ACT end poses;
assembly-mode counts of sec. 4.4 (real solutions / feasible solutions).
"""

from __future__ import annotations

import typing

SAMPLE_PERIOD_S = 0.1
"""Time between two configurations of every trajectory in the paper (sec. 3.4)."""


class PublishedPose(typing.NamedTuple):
    name: str
    x: float
    z: float
    theta_deg: float
    psi_deg: float
    det_jd: float | None          # paper's theoretical |J_D| at the end pose (None: not given)
    omega34_deg: float | None     # paper's theoretical Omega_3,4 at the end pose
    note: str


PUBLISHED_END_POSES: tuple[PublishedPose, ...] = (
    PublishedPose('VT1', 0.2174, 0.7052, 27.74, 14.0, 0.0194, 2.90,
                  'Table 3 pose, Table 6 theory'),
    PublishedPose('VT2', 0.087, 0.705, -3.93, 3.38, 0.0137, 1.44, 'Table 3 pose, Table 6 theory'),
    PublishedPose('VT3', 0.088, 0.724, 6.39, 15.66, 0.0145, 0.73, 'Table 3 pose, Table 6 theory'),
    PublishedPose('ACT1', 0.016, 0.7076, -14.67, 20.0, None, 0.0,
                  'Table 4 pose; sec. 3.6: Omega_3,4 = 0, |J_D| > 0 (AC point)'),
    PublishedPose('ACT2', -0.1, 0.75, -15.0, 0.0, None, 0.0,
                  'Table 4 pose; sec. 3.6: Omega_3,4 = 0, |J_D| > 0 (AC point)'),
    PublishedPose('ACT3', -0.144, 0.7047, 7.78, 16.8, None, 1.89,
                  'Table 4 pose; sec. 3.6: Omega = 1.89 deg, not an AC point in simulation'),
)

PAPER_ASSEMBLY_MODES: dict[str, tuple[int, int]] = {'ACT1': (8, 3), 'ACT2': (8, 4), 'ACT3': (4, 2)}
"""Sec. 4.4: real forward-kinematics solutions and feasible ones at the ACT end poses."""


class Table5Row(typing.NamedTuple):
    name: str
    det_theory: float
    det_measured: float
    omega_theory_deg: float
    omega_measured_deg: float
    execution: str


TABLE5: tuple[Table5Row, ...] = (
    Table5Row('TT1', 0.0041, 0.0041, 0.0193, 0.0000, 'stops at sample 89'),
    Table5Row('TT2', -0.0213, 0.0113, 0.0000, 1.0508, 'stops at sample 150'),
    Table5Row('TT3', -0.0094, 0.0109, 0.0011, 0.9470, 'stops at sample 226'),
    Table5Row('TT4', -0.0106, 0.0152, 0.0000, 1.9782, 'stops at sample 166'),
    Table5Row('TT5', 0.0143, 0.0163, 0.8077, 1.1556, 'stops at sample 191'),
    Table5Row('TT6', 0.0227, 0.0195, 2.7428, 2.6781, 'complete'),
    Table5Row('TT7', 0.0229, 0.0207, 3.5220, 3.1103, 'complete'),
    Table5Row('TT8', 0.0227, 0.0217, 2.7428, 2.6425, 'complete'),
    Table5Row('TT9', 0.0194, 0.0166, 2.9023, 2.5478, 'complete'),
)
"""Table 5 as printed (|J_D| min unitless, Omega_3,4 min deg). Averages 0.0151 and 1.7900."""

PAPER_LIMITS = (0.015, 1.80)
"""The limits the paper derived from Table 5."""


class Table6Row(typing.NamedTuple):
    name: str
    det_theory: float
    det_measured: float
    omega_theory_deg: float
    omega_measured_deg: float


TABLE6: tuple[Table6Row, ...] = (
    Table6Row('VT1', 0.0194, 0.0166, 2.90, 2.54),
    Table6Row('VT2', 0.0137, 0.0140, 1.44, 1.59),
    Table6Row('VT3', 0.0145, 0.0174, 0.73, 1.29),
)
"""Table 6 as printed."""
