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
Loess (Cleveland 1979) local regression, used as the paper does (sec. 4.1).

It smooths the 8.3 ms OptiTrack samples and resamples them to 0.1 s.

Local linear fit with tricube weights over a fixed time window, no robustness iterations. It is
a few lines of numpy; the alternative (statsmodels' lowess) would bring statsmodels, pandas and
patsy for one function, and it evaluates only at the data points, so resampling would need a
second interpolation step.
"""

from __future__ import annotations

import numpy as np

DEFAULT_SPAN_S = 0.25
"""Loess window (s): about 30 OptiTrack samples at 120 Hz."""


def loess(t: np.ndarray, y: np.ndarray, t_out: np.ndarray, span_s: float = DEFAULT_SPAN_S,
          degree: int = 1) -> np.ndarray:
    """
    Loess estimate of y(t) at t_out. y may be (M,) or (M, K); t must be increasing.

    Each output uses the samples within span_s / 2 of it, weighted by the tricube kernel
    (1 - |d/h|^3)^3, and a weighted polynomial fit of the given degree (1 or 2). Outputs with
    fewer than degree + 2 samples in their window are NaN.
    """
    t = np.asarray(t, dtype=float)
    y2 = np.asarray(y, dtype=float)
    squeeze = y2.ndim == 1
    if squeeze:
        y2 = y2[:, None]
    if degree not in (1, 2):
        raise ValueError('degree must be 1 or 2')
    if t.ndim != 1 or len(t) != len(y2):
        raise ValueError('t and y must have the same length')
    if np.any(np.diff(t) <= 0):
        raise ValueError('t must be strictly increasing')
    t_out = np.atleast_1d(np.asarray(t_out, dtype=float))
    h = span_s / 2.0
    lo = np.searchsorted(t, t_out - h, side='left')
    hi = np.searchsorted(t, t_out + h, side='right')
    width = int(np.max(hi - lo)) if len(t_out) else 0
    idx = lo[:, None] + np.arange(max(width, 1))[None, :]
    valid = idx < hi[:, None]
    idx = np.minimum(idx, len(t) - 1)
    d = (t[idx] - t_out[:, None]) / h
    w = np.where(valid, np.clip(1.0 - np.abs(d) ** 3, 0.0, None) ** 3, 0.0)
    basis = np.stack([d ** p for p in range(degree + 1)], axis=-1)        # (n_out, width, p)
    wb = basis * w[..., None]
    gram = np.einsum('nwp,nwq->npq', wb, basis)
    rhs = np.einsum('nwp,nwk->npk', wb, y2[idx])
    enough = np.sum(w > 0, axis=1) >= degree + 2
    gram[~enough] = np.eye(degree + 1)
    coef = np.linalg.solve(gram, rhs)                                      # (n_out, p, k)
    out = coef[:, 0, :]
    out[~enough] = np.nan
    return out[:, 0] if squeeze else out


def resample_grid(t_start: float, t_end: float, period_s: float = 0.1) -> np.ndarray:
    """Sample times t_start, t_start + period, ... up to t_end (inclusive within 1e-9)."""
    n = int(np.floor((t_end - t_start) / period_s + 1e-9)) + 1
    return t_start + np.arange(max(n, 0)) * period_s
