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
PNG figures in the style of the paper's Figs.

6/7, 13/14 (indices along trajectories), 10/17 (normalised rate of change, eq. 23) and 11 (AC
trajectories). matplotlib, Agg backend.
"""

from __future__ import annotations

import pathlib
import typing

import matplotlib

matplotlib.use('Agg')
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from .analyze import Analysis  # noqa: E402
from ..monitoring.decision import Limits  # noqa: E402


def normalised_rate(values: np.ndarray, dt: float) -> np.ndarray:
    """Eq. (23): d(index / index_0)/dt in %/s, the initial value taken as the maximum."""
    if len(values) < 2 or values[0] == 0:
        return np.full(len(values), np.nan)
    return np.gradient(values / values[0] * 100.0, dt)


def _save(fig: typing.Any, axes: typing.Sequence[typing.Any], path: pathlib.Path) -> pathlib.Path:
    """Grid, tight layout, write the PNG and free the figure."""
    for ax in axes:
        ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _loss_line(ax: typing.Any, a: Analysis) -> None:
    ex = a.recording.execution or {}
    if ex.get('result') == 'stopped' and ex.get('stopped_at_sample') is not None:
        ax.axvline(ex['stopped_at_sample'], color='k', linestyle=':', linewidth=1,
                   label='control lost')
    stop = a.summary['stop_sample']
    if stop is not None:
        ax.axvline(stop, color='tab:red', linestyle='--', linewidth=1, label='monitor stop')


def trajectory_figure(a: Analysis, limits: Limits, path: pathlib.Path,
                      note: str = '') -> pathlib.Path:
    """det_jd and Omega_min of one recording, measured and reference, with the limits."""
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    k = np.arange(len(a.t))
    if a.reference is not None:
        kr = np.arange(len(a.reference.det_jd))
        ax1.plot(kr, a.reference.det_jd, color='0.6', label='reference (theory)')
        ax2.plot(kr, a.reference.omega_min_deg, color='0.6', label='reference (theory)')
    ax1.plot(k, a.measured.det_jd, color='tab:blue', label='measured (Loess, 0.1 s)')
    ax2.plot(k, a.measured.omega_min_deg, color='tab:blue', label='measured (Loess, 0.1 s)')
    for sign in (1, -1):
        ax1.axhline(sign * limits.det_jd_limit, color='tab:red', linewidth=0.8)
    ax2.axhline(limits.omega_limit_deg, color='tab:red', linewidth=0.8, label='limit')
    _loss_line(ax1, a)
    _loss_line(ax2, a)
    ax1.set_ylabel('det_jd = det(dq/dX) (-)')
    ax2.set_ylabel('min Omega_ij (deg)')
    ax2.set_xlabel('sample (0.1 s)')
    ax2.set_ylim(bottom=0)
    ax1.set_title(f'{a.recording.name}: det_jd and Omega {note}'.strip())
    ax1.legend(fontsize=7, loc='best')
    ax2.legend(fontsize=7, loc='best')
    return _save(fig, (ax1, ax2), path)


def family_figure(analyses: typing.Sequence[Analysis], limits: Limits, title: str,
                  path: pathlib.Path) -> pathlib.Path:
    """All trajectories of a family (TT, VT or ACT) on one figure, measured values."""
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    for a in analyses:
        n = a.valid
        ax1.plot(np.arange(n), np.abs(a.measured.det_jd[:n]), label=a.recording.name)
        ax2.plot(np.arange(n), a.measured.omega_min_deg[:n], label=a.recording.name)
    ax1.axhline(limits.det_jd_limit, color='tab:red', linewidth=0.8)
    ax2.axhline(limits.omega_limit_deg, color='tab:red', linewidth=0.8)
    ax1.set_ylabel('|det_jd| (-)')
    ax2.set_ylabel('min Omega_ij (deg)')
    ax2.set_xlabel('sample (0.1 s), up to the loss of control')
    ax2.set_ylim(bottom=0)
    ax1.set_title(title)
    ax1.legend(fontsize=7, ncol=3)
    return _save(fig, (ax1, ax2), path)


def rate_figure(a: Analysis, path: pathlib.Path) -> pathlib.Path:
    """Normalised rate of change (eq. 23) of |det_jd| and Omega_3,4 along a recording."""
    n = a.valid
    dt = float(a.t[1] - a.t[0]) if len(a.t) > 1 else 0.1
    det_rate = normalised_rate(np.abs(a.measured.det_jd[:n]), dt)
    om_rate = normalised_rate(a.measured.omega_deg[:n, 5], dt)
    fig, ax = plt.subplots(figsize=(8, 3.5))
    ax.plot(np.arange(n), det_rate, label='|det_jd|_n')
    ax.plot(np.arange(n), om_rate, linestyle='--', label='Omega_3,4 n')
    ax.set_xlabel('sample (0.1 s)')
    ax.set_ylabel('rate of change (%/s)')
    ax.set_title(f'{a.recording.name}: normalised rate of change, eq. (23)')
    ax.legend(fontsize=8)
    return _save(fig, (ax,), path)
