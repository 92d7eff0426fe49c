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
Reference trajectories TT1-TT9 (Table 2), VT1-VT3 (Table 3) and ACT1-ACT3 (Table 4).

The paper describes each motion but leaves out start poses, heights and durations; the values
chosen here (documented per trajectory) aim at the paper's behaviour: TT2-TT4 cross det_jd = 0,
TT1 and TT5 come close, TT6-TT9 stay clear, VT end near the limits, ACT end at or near AC points.
Samples every 0.1 s as in the paper. Poses are (x m, z m, theta rad, psi rad).
"""

from __future__ import annotations

import dataclasses
import math
import typing

import numpy as np

from ..paper import SAMPLE_PERIOD_S
HOME = (0.0, 0.70, 15.0, 0.0)
"""Start of the VT and ACT trajectories (x m, z m, theta deg, psi deg): det_jd = 0.039 >> 0."""


@dataclasses.dataclass(frozen=True)
class TrajectorySpec:
    """One reference trajectory. Angles in degrees here; poses come out in radians."""

    name: str
    family: typing.Literal['TT', 'VT', 'ACT']
    paper: str                                    # the paper's description (Tables 2-4)
    start: tuple[float, float, float, float]      # x, z (m), theta, psi (deg)
    end: tuple[float, float, float, float]
    duration_s: float
    ellipse_height_m: float = 0.0                 # z bulge sin(pi s) * height along the path
    sequential: bool = False                      # one coordinate after the other (VT, ACT)

    def samples(self) -> int:
        return int(round(self.duration_s / SAMPLE_PERIOD_S)) + 1

    def poses(self) -> np.ndarray:
        """
        Return the reference poses, shape (N, 4), at 0.1 s.

        Smooth (cosine) velocity profiles.
        """
        n = self.samples()
        start = np.array(self.start, dtype=float)
        end = np.array(self.end, dtype=float)
        u = np.linspace(0.0, 1.0, n)
        if self.sequential:
            moving = [k for k in range(4) if end[k] != start[k]]
            out = np.repeat(start[None, :], n, axis=0)
            for slot, k in enumerate(moving):
                lo, hi = slot / len(moving), (slot + 1) / len(moving)
                s = _ramp(np.clip((u - lo) / (hi - lo), 0.0, 1.0))
                out[:, k] = start[k] + s * (end[k] - start[k])
        else:
            s = _ramp(u)
            out = start + s[:, None] * (end - start)
            out[:, 1] += self.ellipse_height_m * np.sin(math.pi * s)
        out[:, 2:] = np.radians(out[:, 2:])
        return out


def _ramp(u: np.ndarray) -> np.ndarray:
    """0 -> 1 with zero velocity at both ends."""
    return 0.5 * (1.0 - np.cos(math.pi * u))


TRAJECTORIES: tuple[TrajectorySpec, ...] = (
    TrajectorySpec('TT1', 'TT',
                   'complete internal-external knee rotation: psi 0 -> 59 deg at x = -0.155 m',
                   (-0.155, 0.70, 0.0, 0.0), (-0.155, 0.70, 0.0, 59.0), 24.0),
    TrajectorySpec('TT2', 'TT', '0.2 m on x, 0.1 m on z, theta 15 deg, psi 59 deg simultaneously',
                   (-0.10, 0.70, -15.0, -25.0), (0.10, 0.80, 0.0, 34.0), 24.0),
    TrajectorySpec('TT3', 'TT', 'elliptical z(x) over 0.2 m of x, theta 4 deg, psi 4 deg',
                   (0.025, 0.62, 0.0, 10.0), (0.225, 0.62, 4.0, 14.0), 30.0, 0.05),
    TrajectorySpec('TT4', 'TT', 'elliptical z(x) over 0.2 m of x, theta 5 deg, psi 10 deg',
                   (0.0, 0.65, -10.0, 0.0), (0.20, 0.65, -5.0, 10.0), 30.0, 0.05),
    TrajectorySpec('TT5', 'TT',
                   'partial internal-external knee rotation: psi 0 -> 20 deg at x = 0.012 m',
                   (0.012, 0.70, 0.0, 0.0), (0.012, 0.70, 0.0, 20.0), 20.0),
    TrajectorySpec('TT6', 'TT', '0.1 m on x while theta rotates 20 deg and psi 10 deg',
                   (-0.05, 0.70, 0.0, 0.0), (0.05, 0.70, 20.0, 10.0), 15.0),
    TrajectorySpec('TT7', 'TT', 'elliptical z(x) over 0.1 m of x (hip flexion)',
                   (-0.05, 0.70, 10.0, 0.0), (0.05, 0.70, 10.0, 0.0), 35.0, 0.05),
    TrajectorySpec('TT8', 'TT', '0.16 m on x while theta rotates 20 deg and psi 20 deg',
                   (-0.08, 0.70, -10.0, -10.0), (0.08, 0.70, 10.0, 10.0), 15.0),
    TrajectorySpec('TT9', 'TT', '0.2 m on x while theta rotates 20 deg and psi 20 deg',
                   (-0.10, 0.70, -10.0, -10.0), (0.10, 0.70, 10.0, 10.0), 15.0),
    TrajectorySpec('VT1', 'VT',
                   'independent linear motions to x 0.2174, z 0.7052, theta 27.74, psi 14',
                   HOME, (0.2174, 0.7052, 27.74, 14.0), 16.0, sequential=True),
    TrajectorySpec('VT2', 'VT',
                   'independent linear motions to x 0.087, z 0.705, theta -3.93, psi 3.38',
                   HOME, (0.087, 0.705, -3.93, 3.38), 16.0, sequential=True),
    TrajectorySpec('VT3', 'VT',
                   'independent linear motions to x 0.088, z 0.724, theta 6.39, psi 15.66',
                   HOME, (0.088, 0.724, 6.39, 15.66), 16.0, sequential=True),
    TrajectorySpec('ACT1', 'ACT',
                   'independent linear motions to x 0.016, z 0.7076, theta -14.67, psi 20',
                   HOME, (0.016, 0.7076, -14.67, 20.0), 16.0, sequential=True),
    TrajectorySpec('ACT2', 'ACT', 'independent linear motions to x -0.1, z 0.75, theta -15, psi 0',
                   HOME, (-0.1, 0.75, -15.0, 0.0), 16.0, sequential=True),
    TrajectorySpec('ACT3', 'ACT',
                   'independent linear motions to x -0.144, z 0.7047, theta 7.78, psi 16.8',
                   HOME, (-0.144, 0.7047, 7.78, 16.8), 16.0, sequential=True),
)

BY_NAME = {spec.name: spec for spec in TRAJECTORIES}
