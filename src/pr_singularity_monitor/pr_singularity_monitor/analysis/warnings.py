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
speed_scale and PREDICTED warnings along a trajectory, as the live monitor computes them.

They come from monitoring.approach over the samples in order (latched after the first stop);
also the lead time they give before a stop.
"""

from __future__ import annotations

import typing

import numpy as np

from ..kinematics import Indices
from ..monitoring.approach import Approach, ApproachConfig
from ..monitoring.decision import Level, Limits


class Along(typing.NamedTuple):
    speed_scale: np.ndarray       # (N,)
    time_to_limit_s: np.ndarray   # (N,)
    predicted: np.ndarray         # (N,) bool
    stop_sample: int | None       # first sample judged STOP by the indices


def approach_along(t: np.ndarray, ind: Indices, levels: typing.Sequence[Level], limits: Limits,
                   config: ApproachConfig = ApproachConfig()) -> Along:
    """levels: analyze.levels_along(ind, limits), the stop decision per sample."""
    r_det = np.abs(ind.det_jd) / limits.det_jd_limit
    r_om = ind.omega_min_deg / limits.omega_limit_deg
    if limits.omega_limits_deg:            # per-pair limits: the judged pairs' worst ratio
        lim = np.array(limits.pair_limits)
        with np.errstate(divide='ignore', invalid='ignore'):
            ratios = np.where(lim > 0.0, ind.omega_deg / np.where(lim > 0.0, lim, 1.0), np.inf)
        r_om = np.min(ratios, axis=1)
    approach = Approach(config, limits.warn_margin)
    scale, ttl = np.zeros(len(t)), np.full(len(t), np.nan)
    stop = None
    for k in range(len(t)):
        if stop is None and levels[k] == Level.STOP:
            stop = k
        scale[k], ttl[k] = approach.update(float(t[k]), float(r_det[k]), float(r_om[k]),
                                           stopped=stop is not None)
    predicted = ttl < config.prediction_horizon_s
    return Along(scale, ttl, predicted, stop)


def lead_time(t: np.ndarray, along: Along, bridge_s: float) -> float | None:
    """
    Return the seconds from the start of the PREDICTED warning in force at the stop to the stop.

    Gaps shorter than bridge_s are bridged; None without a stop, 0 when no warning preceded it.
    """
    stop = along.stop_sample
    if stop is None:
        return None
    k = stop
    last = None
    while k >= 0:
        if along.predicted[k]:
            last = k
        elif last is not None and t[last] - t[k] >= bridge_s:
            break
        elif last is None and t[stop] - t[k] >= bridge_s:
            break
        k -= 1
    return 0.0 if last is None else float(t[stop] - t[last])


def false_warnings(t: np.ndarray, along: Along, horizon_s: float) -> int:
    """PREDICTED warnings (rising edges) not followed by a stop within horizon_s."""
    edges = np.nonzero(along.predicted & ~np.concatenate([[False], along.predicted[:-1]]))[0]
    stop_t = None if along.stop_sample is None else t[along.stop_sample]
    if stop_t is not None:
        edges = edges[t[edges] <= stop_t]          # after the stop the latch holds anyway
    return int(sum(1 for k in edges if stop_t is None or stop_t - t[k] > horizon_s))
