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
Approaching a singularity: a speed scale before the stop and the time left to the limit.

Pure, per sample; the monitor and the offline tools use the same class.

- The binding relative index r = min(|det_jd| / det_jd_limit, Omega_min / omega_limit_deg):
  r = 1 at the stop limit, r = 1 + warn_margin at the WARN boundary.
- speed_scale = clip((r - 1) / warn_margin, 0, 1); 0 whenever the stop is asserted. With a
  leaving multiplier k > 1 (MoveIt Servo's leaving_singularity_threshold_multiplier, off at 1)
  the scale never rises faster than along the wider band, clip((r - 1) / (k * warn_margin)):
  out = min(s_approach, max(s_leaving, previous out)). It follows the formula while r falls
  and holds its value until the leaving curve catches up when r rises again, so a sequence that
  oscillates around a boundary sees no speed-up on each turn.
- time_to_limit_s: for each index apart (r_det = |det_jd| / det_jd_limit, r_omega =
  Omega_min / omega_limit_deg), (r_i - 1) / -slope_i with slope_i a least-squares line through
  the judged samples of the last velocity_window_s (first order: the platform keeps its
  velocity), and the sooner of the two: the binding index can change on the way (r is a min,
  with a kink where the two cross). +inf when neither falls, 0 when r <= 1, NaN with fewer than
  3 samples in the window.
"""

from __future__ import annotations

import collections
import dataclasses
import math

MIN_SAMPLES = 3
REBASE_S = 10.0
"""Running sums are kept relative to a reference time, re-based (and recomputed from the
window, flushing rounding) once the newest sample is this far from it."""


@dataclasses.dataclass(frozen=True)
class ApproachConfig:
    leaving_multiplier: float = 1.0        # 1 = no hysteresis
    velocity_window_s: float = 0.1
    prediction_horizon_s: float = 0.5

    def __post_init__(self) -> None:
        if not (math.isfinite(self.leaving_multiplier) and self.leaving_multiplier >= 1.0):
            raise ValueError(f'speed_scale_leaving_multiplier must be >= 1, got '
                             f'{self.leaving_multiplier}')
        if not (math.isfinite(self.velocity_window_s) and self.velocity_window_s > 0):
            raise ValueError(f'velocity_window_s must be > 0, got {self.velocity_window_s}')
        if not (math.isfinite(self.prediction_horizon_s) and self.prediction_horizon_s >= 0):
            raise ValueError(f'prediction_horizon_s must be >= 0, got '
                             f'{self.prediction_horizon_s}')


def relative_indices(det_jd: float, omega_min_deg: float, det_jd_limit: float,
                     omega_limit_deg: float) -> tuple[float, float]:
    """(r_det, r_omega); r = their min. NaN where an index is not a number."""
    r_det, r_om = abs(det_jd) / det_jd_limit, omega_min_deg / omega_limit_deg
    return (r_det if math.isfinite(r_det) else math.nan,
            r_om if math.isfinite(r_om) else math.nan)


def band_scale(r: float, band: float) -> float:
    """clip((r - 1) / band, 0, 1); a zero band is a step at r = 1."""
    if not r > 1.0:
        return 0.0
    if band <= 0.0:
        return 1.0
    return min((r - 1.0) / band, 1.0)


class Approach:
    """speed_scale and time_to_limit_s along one stream of judged samples."""

    def __init__(self, config: ApproachConfig, warn_margin: float) -> None:
        self.config = config
        self.warn_margin = warn_margin
        self.window: collections.deque[tuple[float, float, float]] = collections.deque()
        self.scale = 0.0
        self._t0 = 0.0
        self._sums = [0.0] * 6          # dt, dt^2, r_det, dt r_det, r_om, dt r_om

    def clear(self) -> None:
        """Forget the slope's samples (a re-based or restarted stream)."""
        self.window.clear()
        self._sums = [0.0] * 6

    def _add(self, sample: tuple[float, float, float], sign: float) -> None:
        t, r1, r2 = sample
        d = t - self._t0
        s = self._sums
        s[0] += sign * d
        s[1] += sign * d * d
        s[2] += sign * r1
        s[3] += sign * d * r1
        s[4] += sign * r2
        s[5] += sign * d * r2

    def _rebase(self, t0: float) -> None:
        self._t0, self._sums = t0, [0.0] * 6
        for sample in self.window:
            self._add(sample, 1.0)

    def update(self, stamp: float, r_det: float, r_om: float,
               stopped: bool) -> tuple[float, float]:
        """
        Return (speed_scale, time_to_limit_s) after one judged sample at stamp.

        A NaN index (a rejected sample) gives (0, NaN) and is not part of the slope.
        """
        r = min(r_det, r_om)
        if not math.isfinite(r):
            self.scale = 0.0
            return 0.0, math.nan
        w = self.window
        if w and stamp < w[-1][0]:
            self.clear()
        if not w:
            self._t0 = stamp
        sample = (stamp, r_det, r_om)
        w.append(sample)
        self._add(sample, 1.0)
        while stamp - w[0][0] > self.config.velocity_window_s:
            self._add(w.popleft(), -1.0)
        if stamp - self._t0 > REBASE_S:
            self._rebase(w[0][0])
        ttl = 0.0 if r <= 1.0 else min(self._time_to_limit(1), self._time_to_limit(2))
        if stopped:
            self.scale = 0.0
            return 0.0, ttl
        margin = self.warn_margin
        approach = band_scale(r, margin)
        leaving = band_scale(r, margin * self.config.leaving_multiplier)
        self.scale = min(approach, max(leaving, self.scale))
        return self.scale, ttl

    def _time_to_limit(self, index: int) -> float:
        """
        Return the time until window column `index` (1: r_det, 2: r_omega) reaches 1.

        From its newest value and its least-squares slope (running sums: O(1) per sample at any
        rate).
        """
        w = self.window
        n = len(w)
        if n < MIN_SAMPLES:
            return math.nan
        s_t, s_tt = self._sums[0], self._sums[1]
        s_r, s_tr = self._sums[2 * index], self._sums[2 * index + 1]
        stt = s_tt - s_t * s_t / n
        if not stt > 1e-12 * max(s_tt, 1e-300):
            return math.nan
        slope = (s_tr - s_t * s_r / n) / stt
        if not slope < 0.0:
            return math.inf
        return (w[-1][index] - 1.0) / -slope

    def predicted(self, ttl: float) -> bool:
        """REASON_PREDICTED: the limit is less than prediction_horizon_s away."""
        return ttl < self.config.prediction_horizon_s
