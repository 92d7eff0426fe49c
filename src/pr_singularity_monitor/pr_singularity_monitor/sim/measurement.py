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
What the contender and the monitor see of the robot: encoders and motion capture.

Encoders: the actuators' lengths quantised at the build's resolution, every 10 ms tick.
Motion capture: the physical pose sampled at 120 Hz (linear between ticks), with Gaussian
noise on x, z (0.1 mm by default) and theta, psi (0.05 deg), delivered `latency_s` after its
capture and held to the tick as the builders' x_mocap_sync does (the newest delivered sample).
SYNTHETIC.
"""

from __future__ import annotations

import collections
import math
import typing

import numpy as np


MOCAP_RATE_HZ = 120.0
RESOLUTION_3UPS_M = (2e-5, 2e-5, 2e-5, 1e-5 * 3 / 13)   # encoders.cpp: 20 um; 10 um / gearbox 13/3
RESOLUTION_5P_M = (2e-5 * 3 / 13,) * 3 + (1e-5 * 3 / 13,)


def default_resolution(geometry_name: str) -> tuple[tuple[float, ...], str]:
    """Return the builders' encoder resolution for a build (by name), and its source."""
    if '5p' in geometry_name.lower():
        return RESOLUTION_5P_M, 'their 5P encoders (4.6 / 2.3 um)'
    return RESOLUTION_3UPS_M, 'their 3UPS encoders (20 / 2.3 um)'


class Measurement(typing.NamedTuple):
    """The latest measurement at one tick."""

    t: float                     # the tick (s)
    q: tuple                     # encoders (m), this tick
    pose: tuple | None           # newest delivered mocap pose (x, z, theta, psi), None before
    pose_stamp: float            # its capture time (s); nan before the first
    fresh: bool                  # a new mocap sample was delivered at this tick

    @property
    def pose_age_s(self) -> float:
        return self.t - self.pose_stamp


class Sensors:
    """Encoders and motion capture of one run (seeded noise)."""

    def __init__(self, resolution_m: typing.Sequence[float], rng: np.random.Generator,
                 noise_m: float = 1e-4, noise_deg: float = 0.05, latency_s: float = 0.0) -> None:
        if not (math.isfinite(noise_m) and noise_m >= 0 and math.isfinite(latency_s)
                and latency_s >= 0):
            raise ValueError('mocap noise and latency must be finite and >= 0')
        self.res = np.asarray(resolution_m, dtype=float)
        self.rng = rng
        self.sigma = np.array([noise_m, noise_m, math.radians(noise_deg),
                               math.radians(noise_deg)])
        self.latency = latency_s
        self._next_capture = 0.0
        self._pending: collections.deque = collections.deque()
        self._prev: tuple[float, np.ndarray] | None = None
        self.pose: tuple | None = None
        self.stamp = math.nan

    def measure(self, t: float, q_act: np.ndarray, x_phys: np.ndarray) -> Measurement:
        """Return the measurement at tick t, the robot at q_act / x_phys."""
        q_enc = tuple((np.round(q_act / self.res) * self.res).tolist())
        prev = self._prev if self._prev is not None else (t, x_phys)
        while self._next_capture <= t + 1e-12:
            tc = self._next_capture
            w = 1.0 if t == prev[0] else (tc - prev[0]) / (t - prev[0])
            x = prev[1] + min(max(w, 0.0), 1.0) * (x_phys - prev[1])
            self._pending.append((tc, x + self.sigma * self.rng.normal(size=4)))
            self._next_capture = tc + 1.0 / MOCAP_RATE_HZ
        self._prev = (t, np.array(x_phys, dtype=float))
        fresh = False
        while self._pending and self._pending[0][0] + self.latency <= t + 1e-12:
            tc, x = self._pending.popleft()
            self.pose, self.stamp, fresh = tuple(x.tolist()), tc, True
        return Measurement(t, q_enc, self.pose, self.stamp, fresh)
