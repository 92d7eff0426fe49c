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
Indices along a recording: smoothed measured poses and the reference, side by side.

The pipeline of paper sec. 4.1: Loess smoothing of the mocap poses and resampling to the 0.1 s
reference samples, indices of both, minima (up to the loss of control for a stopped execution),
dominant pair, AC points, assembly mode, and where the monitor's rule would have stopped.
"""

from __future__ import annotations

import math
import typing

import numpy as np

from .recording import Recording
from .smoothing import DEFAULT_SPAN_S, loess, resample_grid
from .warnings import approach_along, false_warnings, lead_time
from ..kinematics import Classification, classify, Indices, PAIR_LABELS, Robot
from ..monitoring.approach import ApproachConfig
from ..monitoring.decision import judge, Level, Limits
from ..paper import SAMPLE_PERIOD_S


class Analysis(typing.NamedTuple):
    recording: Recording
    t: np.ndarray                  # (N,) sample times (s), 0.1 s apart
    measured: Indices              # indices of the smoothed measured poses at t
    reference: Indices | None      # indices of the reference trajectory (its own samples)
    valid: int                     # samples 0..valid-1 are before any loss of control
    levels: list[Level]            # the monitor's rule on the measured samples
    classes: list[Classification]
    summary: dict[str, typing.Any]


def judged_indices(ind: Indices, limits: Limits) -> Indices:
    """
    Return ind with omega_min_deg and dominant_pair over the judged pairs only.

    Per-pair limits, 0 = not judged, as the monitor's status gives them; ind unchanged with
    the scalar limit.

    A NaN Omega of a judged pair makes that sample's omega_min_deg NaN (never safe).
    """
    if not limits.omega_limits_deg or len(ind.det_jd) == 0:
        return ind
    judged = np.array(limits.pair_limits) > 0.0
    omega = np.where(judged, ind.omega_deg, np.inf)
    k = np.argmin(np.where(np.isnan(omega), -np.inf, omega), axis=1)
    rows = np.arange(len(k))
    om_min = omega[rows, k]
    limbs = np.array([[int(lab[0]), int(lab[1])] for lab in PAIR_LABELS])
    return ind._replace(omega_min_deg=om_min, dominant_pair=limbs[k])


def levels_along(ind: Indices, limits: Limits) -> list[Level]:
    """Apply the monitor's rule (decision.judge) to every sample; mode = sign of sample 0."""
    if len(ind.det_jd) == 0:
        return []
    mode = int(np.sign(ind.det_jd[0]))
    return [judge(float(d), float(o), mode, limits, tuple(om))[0]
            for d, o, om in zip(ind.det_jd, ind.omega_min_deg, ind.omega_deg)]


def limits_summary(limits: Limits) -> dict[str, typing.Any]:
    """Return the limits as the JSON summaries give them (per-pair limits, unjudged pairs)."""
    return {'det_jd_limit': limits.det_jd_limit, 'omega_limit_deg': limits.omega_limit_deg,
            'omega_limits_deg': dict(zip(PAIR_LABELS, limits.pair_limits)),
            'unjudged_pairs': list(limits.unjudged_pairs)}


def stop_sample(levels: typing.Sequence[Level], count: int | None = None) -> int | None:
    """First of samples 0..count-1 at which the rule stops, or None."""
    return next((k for k, level in enumerate(levels[:count]) if level == Level.STOP), None)


def minima(ind: Indices, count: int | None = None) -> dict[str, typing.Any]:
    """Minima over samples 0..count-1: |det_jd|, each Omega, and where they are."""
    n = len(ind.det_jd) if count is None else count
    if n == 0:
        return {'det_jd_min': None, 'det_jd_min_sample': None, 'omega_min_deg': {},
                'omega_min_overall_deg': None, 'omega_min_sample': None, 'dominant_pair': None}
    det = ind.det_jd[:n]
    k_det = int(np.nanargmin(np.abs(det)))
    omega = ind.omega_deg[:n]
    k_om = int(np.nanargmin(ind.omega_min_deg[:n]))
    return {
        'det_jd_min': float(det[k_det]),
        'det_jd_min_sample': k_det,
        'omega_min_deg': {lab: float(np.nanmin(omega[:, p])) for p, lab in enumerate(PAIR_LABELS)},
        'omega_min_overall_deg': float(ind.omega_min_deg[k_om]),
        'omega_min_sample': k_om,
        'dominant_pair': [int(v) for v in ind.dominant_pair[k_om]],
    }


def analyze(rec: Recording, robot: Robot, limits: Limits,
            span_s: float = DEFAULT_SPAN_S,
            approach: ApproachConfig = ApproachConfig()) -> Analysis:
    """Analysis of one recording (see the module docstring)."""
    raw = judged_indices(robot.indices(rec.x_pose), limits)
    start = float(rec.t_ref[0]) if len(rec.t_ref) else float(rec.t_pose[0])
    t = resample_grid(start, float(rec.t_pose[-1]), SAMPLE_PERIOD_S)
    t = t[t >= rec.t_pose[0] - 1e-9]
    x = loess(rec.t_pose, rec.x_pose, t, span_s=span_s)
    keep = np.all(np.isfinite(x), axis=1)
    t, x = t[keep], x[keep]
    measured = judged_indices(robot.indices(x), limits)
    reference = judged_indices(robot.indices(rec.x_ref), limits) if len(rec.x_ref) else None
    valid = len(t)
    execution = rec.execution or {}
    if execution.get('result') == 'stopped' and execution.get('stopped_at_sample') is not None:
        valid = min(valid, int(execution['stopped_at_sample']) + 1)
    levels = levels_along(measured, limits)
    classes = classify(measured, det_jd_limit=limits.det_jd_limit,
                       omega_limit_deg=limits.omega_limit_deg)
    ac = [k for k in range(valid) if classes[k] == Classification.AC_POINT]
    signs = np.sign(measured.det_jd[:valid])
    changes = [int(k) + 1 for k in np.where(signs[1:] != signs[:-1])[0]]
    ik = _ik_residual(rec, robot, t[:valid], x[:valid])
    summary = {
        'bag': rec.name,
        'samples': valid,
        'samples_recorded': len(t),
        'sample_period_s': SAMPLE_PERIOD_S,
        'execution': rec.execution,
        **minima(measured, valid),
        'stop_sample': stop_sample(levels, valid),
        'limits': limits_summary(limits),
        'reference': ({**minima(reference), 'samples': len(rec.x_ref),
                       'stop_sample': stop_sample(levels_along(reference, limits))}
                      if reference is not None else None),
        'ac_points': {'count': len(ac), 'first_sample': ac[0] if ac else None},
        'assembly_mode': {'start_sign': int(signs[0]) if valid else None, 'sign_changes': changes},
        'mocap': {'poses': len(rec.t_pose), 'rejected': rec.rejected,
                  'y_offset_max_m': float(np.max(np.abs(rec.y_offset))),
                  'off_model_max_deg': float(np.degrees(np.max(rec.off_model_rad)))},
        'ik_residual_max_m': ik,
        'assembly_modes': {'start': _modes(rec, robot, t[:valid], x[:valid], 0),
                           'end': _modes(rec, robot, t[:valid], x[:valid], -1)},
        'smoothing': {'method': 'loess, local linear, tricube', 'span_s': span_s},
    }
    along = approach_along(rec.t_pose, raw, levels_along(raw, limits), limits, approach)
    summary['approach'] = {
        'on': "recorded poses as they are (the live monitor's view), not smoothed",
        'speed_scale_min': float(np.min(along.speed_scale)) if len(along.speed_scale) else None,
        'first_predicted_s': (float(rec.t_pose[np.argmax(along.predicted)])
                              if np.any(along.predicted) else None),
        'stop_s': None if along.stop_sample is None else float(rec.t_pose[along.stop_sample]),
        'lead_time_s': lead_time(rec.t_pose, along, approach.velocity_window_s),
        'false_warnings': false_warnings(rec.t_pose, along, approach.prediction_horizon_s),
        'prediction_horizon_s': approach.prediction_horizon_s,
        'velocity_window_s': approach.velocity_window_s,
    }
    if len(rec.t_controller):
        summary['controller_omega_max_diff_deg'] = controller_omega_diff(rec, robot)
    return Analysis(rec, t, measured, reference, valid, levels, classes, summary)


def controller_omega_diff(rec: Recording, robot: Robot, tol_s: float = 5e-4) -> float | None:
    """
    Return max |our Omega - the controller's| (deg) over the samples in both.

    Our Omega on the recorded poses as they are (not smoothed), paired with the controller's
    sample of the same time (within tol_s). None when no sample is in both.
    """
    if not len(rec.t_pose):
        return None
    k = np.clip(np.searchsorted(rec.t_pose, rec.t_controller), 0, len(rec.t_pose) - 1)
    prev = np.clip(k - 1, 0, len(rec.t_pose) - 1)
    near = np.where(np.abs(rec.t_pose[prev] - rec.t_controller)
                    < np.abs(rec.t_pose[k] - rec.t_controller), prev, k)
    both = np.abs(rec.t_pose[near] - rec.t_controller) <= tol_s
    if not np.any(both):
        return None
    ours = robot.indices(rec.x_pose[near[both]]).omega_deg
    diff = np.abs(ours - rec.omega_controller[both])
    return float(np.nanmax(diff)) if np.any(np.isfinite(diff)) else None


def _ik_residual(rec: Recording, robot: Robot, t: np.ndarray, x: np.ndarray) -> float | None:
    """
    Return max |q_IK(smoothed pose) - q_encoders| over the valid samples (m).

    None without encoders.
    """
    if len(rec.t_joint) == 0 or len(t) == 0:
        return None
    q_enc = np.column_stack([np.interp(t, rec.t_joint, rec.q_joint[:, i]) for i in range(4)])
    value = float(np.max(np.abs(robot.inverse(x) - q_enc)))
    return value if math.isfinite(value) else None


def _modes(rec: Recording, robot: Robot, t: np.ndarray, x: np.ndarray,
           k: int) -> dict[str, typing.Any] | None:
    """
    Return the forward-kinematics solutions at the encoder lengths of sample k.

    And which one the measured (smoothed) pose is on: the assembly mode the robot is in there.
    """
    if len(rec.t_joint) == 0 or len(t) == 0:
        return None
    q = np.array([np.interp(t[k], rec.t_joint, rec.q_joint[:, i]) for i in range(4)])
    sol = robot.forward(q)
    if len(sol.poses) == 0:
        return {'real': 0, 'z_positive': 0, 'feasible': 0, 'measured_on': None,
                'reason': sol.reason}
    gaps = np.max(np.abs(sol.poses - x[k]), axis=1)
    j = int(np.argmin(gaps))
    return {'real': len(sol.poses), 'z_positive': int(np.sum(sol.poses[:, 1] > 0)),
            'feasible': int(sol.feasible.sum()), 'measured_on': j,
            'measured_gap': float(gaps[j]), 'det_jd_of_mode': float(sol.det_jd[j])}
