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

"""The governor's parameters, checked on construction (a node refuses bad ones at start)."""

from __future__ import annotations

import dataclasses
import math

from ..monitoring.decision import Limits


@dataclasses.dataclass(frozen=True)
class GovernorConfig:
    """
    Parameters (SI units). The defaults and where each comes from are in docs/governor.md.

    max_speed_m_s 0.05 and max_accel_m_s2 4.0: above everything in the builders' references
    (20 mm/s, 3 m/s^2 at the worst tick), so a safe reference is never rate-limited, and well
    below the monitor's glitch speed (0.5 m/s).
    """

    limits: Limits = Limits()
    max_speed_m_s: float = 0.05
    max_accel_m_s2: float = 4.0
    period_s: float = 0.01
    band: float = 0.10              # hysteresis in r: rejoin only when r_ref >= 1 + m + band
    margin_floor: float = 0.03      # the least margin in r, whatever the estimates say
    k_noise: float = 4.5            # mocap noise margin, standard deviations (white, per sample)
    k_clearance: float = 3.0        # joint-play margin, standard deviations (slow, ~1 s)
    noise_m: float = 1e-4           # mocap, 1 sigma, x and z (m)
    noise_deg: float = 0.05         # mocap, 1 sigma, theta and psi (deg)
    clearance_sigma_m: float = 2e-4  # actuator-space joint play, 1 sigma (m)
    stroke_margin_m: float = 0.002  # the command stays this far inside the strokes
    reach_m: float = 0.03           # farther than this from the reference: HOLD, not chase
    max_sign_changes_per_s: int = 2  # per actuator, of the deviation
    fd_step: float = 1e-6           # finite-difference step of the gradients (m, rad)
    near_ratio: float = 2.5         # r_ref above this: far from every limit (no gradients)
    max_jump_m: float = 0.008       # a reference moving more in one sample is caught up with

    def __post_init__(self) -> None:
        positive = ('max_speed_m_s', 'max_accel_m_s2', 'period_s', 'k_noise', 'k_clearance',
                    'reach_m', 'fd_step', 'near_ratio', 'max_jump_m')
        non_negative = ('band', 'margin_floor', 'noise_m', 'noise_deg', 'clearance_sigma_m',
                        'stroke_margin_m')
        for name in positive + non_negative:
            value = getattr(self, name)
            ok = isinstance(value, (int, float)) and not isinstance(value, bool) and \
                math.isfinite(value) and (
                value > 0 if name in positive else value >= 0)
            if not ok:
                bound = '> 0' if name in positive else '>= 0'
                raise ValueError(f'{name} must be a finite number {bound}, got {value!r}')
        if not (isinstance(self.max_sign_changes_per_s, int)
                and not isinstance(self.max_sign_changes_per_s, bool)
                and 1 <= self.max_sign_changes_per_s <= 1000):
            raise ValueError('max_sign_changes_per_s must be an integer in 1..1000, got '
                             f'{self.max_sign_changes_per_s!r}')
        if self.max_jump_m > 0.05:
            raise ValueError('max_jump_m must be at most 0.05 m (each followed step is checked '
                             f'every 2 mm along it), got {self.max_jump_m!r}')
        if self.near_ratio <= 1.0 + self.band + self.margin_floor:
            raise ValueError('near_ratio must exceed 1 + band + margin_floor')
