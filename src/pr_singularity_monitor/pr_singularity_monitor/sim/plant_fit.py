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
Fit plant A (per actuator: delay + first-order lag + bias) to a replay log of the robot.

The builders' replay logs hold, row for row every 10 ms, the reference (`ref_qinde_*`), the
reference the controller was given (`mod_qind_*`, the evader's or releaser's output) and the
encoders (`med_qind_*`). Input: the applied reference; output: the encoders. The fit uses the
rows before the applied reference first leaves the reference (the evader or releaser acting,
near a singularity, where the robot is not the linear plant this models), unless told. For each
actuator every delay 1..max_delay ticks (the encoders of a tick cannot show that tick's
command) and time constant 0..max_tau (10 ms grid) is tried; the bias is the mean residual
(least squares for that delay and lag). Nothing of theirs is shipped: the user passes the
folder.
"""

from __future__ import annotations

import math
import pathlib
import typing

import numpy as np

from .references import TICK_S
from ..importers import pr4dof_refs


class ActuatorFit(typing.NamedTuple):
    delay_s: float
    tau_s: float
    bias_m: float
    rms_m: float            # of encoders - model over the fitted rows
    max_m: float
    rms_raw_m: float        # of encoders - applied reference (no model): what the fit explains


class PlantFit(typing.NamedTuple):
    actuators: tuple[ActuatorFit, ...]
    rows: int               # rows fitted
    total_rows: int
    files: tuple[str, str, str]   # reference, applied, encoders (file names)


def find_log(folder: str | pathlib.Path) -> tuple[pathlib.Path, pathlib.Path, pathlib.Path]:
    """Find the reference, applied and encoder files of a replay log folder (or ValueError)."""
    folder = pathlib.Path(folder)
    found = []
    for prefix in ('ref_qinde_', 'mod_qind_', 'med_qind_'):
        names = sorted(p for p in folder.glob(prefix + '*.txt')
                       if not p.stem.endswith(('_evader', '_releaser')))
        if not names:
            raise ValueError(f'{folder}: no {prefix}*.txt file (a replay log has ref_qinde_*, '
                             'mod_qind_* and med_qind_*)')
        found.append(names[0])
    return found[0], found[1], found[2]


def lag_response(u: np.ndarray, delay: int, tau_s: float) -> np.ndarray:
    """Delay (ticks) then first-order lag of a signal, starting at rest at u[0]."""
    shifted = np.concatenate([np.full(delay, u[0]), u[:len(u) - delay]]) if delay else u.copy()
    if tau_s <= 0.0:
        return shifted
    a = 1.0 - math.exp(-TICK_S / tau_s)
    from scipy.signal import lfilter

    y, _ = lfilter([a], [1.0, a - 1.0], shifted, zi=[(1.0 - a) * shifted[0]])
    return y


def fit_actuator(u: np.ndarray, y: np.ndarray, max_delay: int = 40,
                 max_tau_s: float = 0.5) -> ActuatorFit:
    """Find the delay, lag and bias that best explain y from u (least squares over the grid)."""
    best = None
    taus = np.arange(0, int(round(max_tau_s / TICK_S)) + 1) * TICK_S
    for delay in range(1, max_delay + 1):
        for tau in taus:
            model = lag_response(u, delay, float(tau))
            resid = y - model
            bias = float(np.mean(resid))
            rms = float(np.sqrt(np.mean((resid - bias) ** 2)))
            if best is None or rms < best[0]:
                best = (rms, delay, float(tau), bias, float(np.max(np.abs(resid - bias))))
    rms, delay, tau, bias, worst = best
    return ActuatorFit(delay * TICK_S, tau, bias, rms, worst,
                       float(np.sqrt(np.mean((y - u) ** 2))))


def fit_log(folder: str | pathlib.Path, rows: int | None = None) -> PlantFit:
    """Fit the four actuators of a replay log (rows: how many to fit; default see above)."""
    ref_path, mod_path, med_path = find_log(folder)
    ref, mod, med = (pr4dof_refs.read_rows(p) for p in (ref_path, mod_path, med_path))
    n = min(len(ref), len(mod), len(med))
    if rows is None:
        apart = np.nonzero(np.max(np.abs(mod[:n] - ref[:n]), axis=1) > 1e-6)[0]
        rows = int(apart[0]) if len(apart) else n
    rows = min(rows, n)
    if rows < 100:
        raise ValueError(f'{folder}: only {rows} rows to fit (need 100)')
    fits = tuple(fit_actuator(mod[:rows, i], med[:rows, i]) for i in range(4))
    return PlantFit(fits, rows, n, (ref_path.name, mod_path.name, med_path.name))


def tracking_error(fit: PlantFit, folder: str | pathlib.Path) -> list[tuple[float, float]]:
    """(rms, max) per actuator of simulated vs their encoders over the fitted rows, m."""
    _, mod_path, med_path = find_log(folder)
    mod, med = pr4dof_refs.read_rows(mod_path), pr4dof_refs.read_rows(med_path)
    out = []
    for i, a in enumerate(fit.actuators):
        model = lag_response(mod[:fit.rows, i], int(round(a.delay_s / TICK_S)), a.tau_s) \
            + a.bias_m
        err = med[:fit.rows, i] - model
        out.append((float(np.sqrt(np.mean(err ** 2))), float(np.max(np.abs(err)))))
    return out
