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
Pre-flight check of a planned trajectory (CSV t,x,z,theta_deg,psi_deg) against the limits.

It reports the samples below them, the first one, the dominant pair and the time left before
it; the lowest speed_scale and the first PREDICTED warning the live monitor would give along
it.

The builders' reference files are read directly: --pr4dof-ref ref_cart_* (x z theta psi, m and
rad, one row per --period) or --pr4dof-qinde ref_qinde_* (q13 q23 q33 q42, m) through the
forward kinematics along one assembly branch.

The strokes (the geometry file's, or --strokes) are printed with their source; samples past
them are reported (sample numbers, distance in mm), and judged like every other sample.
"""

from __future__ import annotations

import argparse
import json
import typing

import numpy as np

from .common import (add_geometry_argument, add_pair_limits_argument, CliError, fmt, format_table,
                     load_robot, read_csv_columns, strokes_in_force)
from ..analysis import strokes
from ..analysis.analyze import judged_indices, levels_along, limits_summary
from ..analysis.calibration import read_limits_yaml
from ..analysis.warnings import approach_along
from ..importers import pr4dof_refs
from ..kinematics import ACTUATORS, Robot
from ..monitoring.decision import Level, Limits, LimitsError

COLUMNS = ('t', 'x', 'z', 'theta_deg', 'psi_deg')


def add_arguments(parser: argparse.ArgumentParser) -> None:
    src = parser.add_mutually_exclusive_group(required=True)
    src.add_argument('plan', nargs='?',
                     help='CSV with columns t,x,z,theta_deg,psi_deg (s, m, deg)')
    src.add_argument('--pr4dof-ref', metavar='FILE',
                     help='their ref_cart_* file: x z theta psi (m, rad) per row, no header')
    src.add_argument('--pr4dof-qinde', metavar='FILE',
                     help='their ref_qinde_* file: q13 q23 q33 q42 (m) per row, no header; poses '
                     'by forward kinematics')
    parser.add_argument('--period', type=float, default=0.01,
                        help='row period of a pr4dof file (s, default 0.01: their controller)')
    parser.add_argument('--initial-pose', type=float, nargs=4, metavar=('X', 'Z', 'THETA_DEG',
                                                                        'PSI_DEG'),
                        help='--pr4dof-qinde: start on the assembly mode nearest this pose '
                        '(default: the feasible one with the smallest |theta| + |psi|)')
    parser.add_argument('--limits', help="limits YAML (default: the paper's 0.015 / 1.80 deg)")
    add_pair_limits_argument(parser)
    parser.add_argument('--json', action='store_true')
    add_geometry_argument(parser)


def read_plan(path: str) -> tuple[np.ndarray, np.ndarray]:
    """Read the times (N,) and poses (N, 4, m and rad) of a plan; CliError for bad content."""
    arr = read_csv_columns(path, COLUMNS)
    if not np.all(np.isfinite(arr)):
        raise CliError(f'{path}: non-finite values')
    if np.any(np.diff(arr[:, 0]) <= 0):
        raise CliError(f'{path}: t must increase')
    x = arr[:, 1:].copy()
    x[:, 2:] = np.radians(x[:, 2:])
    return arr[:, 0], x


def read_pr4dof(args: argparse.Namespace, robot: typing.Any) -> tuple[np.ndarray, np.ndarray]:
    """Read the times and poses of a pr4dof reference file (ref_cart or ref_qinde)."""
    if not (np.isfinite(args.period) and args.period > 0):
        raise CliError('--period must be > 0')
    try:
        if args.pr4dof_ref:
            x = pr4dof_refs.read_rows(args.pr4dof_ref)
        else:
            near = None
            if args.initial_pose:
                near = list(args.initial_pose[:2]) + [np.radians(v) for v in args.initial_pose[2:]]
            x = pr4dof_refs.poses_from_lengths(
                robot, pr4dof_refs.read_rows(args.pr4dof_qinde), near).poses
    except pr4dof_refs.RefFileError as err:
        raise CliError(str(err)) from err
    return np.arange(len(x)) * args.period, x


def load_limits(args: argparse.Namespace) -> Limits:
    """--limits file (with its omega_limits_deg), --omega-limits-deg over it; default paper."""
    try:
        if args.limits:
            lim = read_limits_yaml(args.limits)
            limits = Limits(lim.det_jd_limit, lim.omega_limit_deg,
                            omega_limits_deg=lim.omega_limits_deg)
        else:
            limits = Limits()
        if args.omega_limits_deg:
            limits = Limits(limits.det_jd_limit, limits.omega_limit_deg, limits.warn_margin,
                            tuple(args.omega_limits_deg))
    except (ValueError, LimitsError) as err:
        raise CliError(str(err)) from err
    return limits


def checked_bounds(robot: Robot, poses: np.ndarray, q: np.ndarray) -> None:
    """Refuse (CliError) the first pose that is not finite or outside z_min or the angle bounds."""
    g = robot.geometry
    with np.errstate(invalid='ignore'):
        bad = (~np.all(np.isfinite(poses), axis=1) | ~(poses[:, 1] >= g.z_min)
               | ~(np.abs(poses[:, 2]) <= g.theta_max) | ~(np.abs(poses[:, 3]) <= g.psi_max))
    if np.any(bad):
        k = int(np.argmax(bad))
        broken = [b for b in robot.pose_violations(poses[k], q[k])
                  if not b.startswith(ACTUATORS)]
        raise CliError(f"pose {k} is unreachable: {'; '.join(broken)}")


def run(args: argparse.Namespace) -> int:
    robot = load_robot(args)
    in_force = strokes_in_force(args, robot)
    limits = load_limits(args)
    t, x = read_pr4dof(args, robot) if args.plan is None else read_plan(args.plan)
    q = robot.inverse(x)
    checked_bounds(robot, x, q)
    past = strokes.past_strokes(q, robot.geometry.q_min, robot.geometry.q_max)
    ind = judged_indices(robot.indices(x), limits)
    levels = levels_along(ind, limits)
    below = [k for k, level in enumerate(levels) if level == Level.STOP]
    along = approach_along(t, ind, levels, limits)
    predicted = np.nonzero(along.predicted)[0]
    first_predicted = int(predicted[0]) if len(predicted) else None
    first = below[0] if below else None
    k_om = int(np.nanargmin(ind.omega_min_deg)) if np.any(np.isfinite(ind.omega_min_deg)) else 0
    k_det = int(np.argmin(np.abs(ind.det_jd)))
    result = {
        'samples': len(t),
        'first_sample': first,
        'first_time_s': None if first is None else float(t[first]),
        'time_left_s': None if first is None else float(t[first] - t[0]),
        'samples_below': len(below),
        'dominant_pair': [int(v) for v in ind.dominant_pair[first if first is not None else k_om]],
        'det_jd_min': float(ind.det_jd[k_det]),
        'det_jd_min_sample': k_det,
        'omega_min_deg': float(ind.omega_min_deg[k_om]),
        'omega_min_sample': k_om,
        'limits': limits_summary(limits),
        'speed_scale_min': float(np.min(along.speed_scale)),
        'first_predicted_sample': first_predicted,
        'first_predicted_time_s': None if first_predicted is None else float(t[first_predicted]),
        'strokes': in_force.as_dict(),
        'past_strokes': past,
    }
    if args.json:
        print(json.dumps(result, indent=2))
        return 0
    print(format_table(['samples', 'below limits', 'first', 't_first_s', 'pair', 'det_min',
                        'Omega_min_deg', 'speed_min', 'first_predicted'],
                       [[str(len(t)), str(len(below)), '-' if first is None else str(first),
                         '-' if first is None else f'{t[first]:.2f}',
                         '{}{}'.format(*result['dominant_pair']), fmt(result['det_jd_min'], 4),
                         fmt(result['omega_min_deg'], 3), fmt(result['speed_scale_min'], 3),
                         '-' if first_predicted is None else str(first_predicted)]]))
    print(in_force.text())
    print('\n'.join(strokes.describe(past)))
    unjudged = (f"; pair(s) {', '.join(limits.unjudged_pairs)} not judged"
                if limits.unjudged_pairs else '')
    if first is None:
        print(f'the plan stays above the limits (|det_jd| {limits.det_jd_limit}, '
              f"Omega {' '.join(f'{v:g}' for v in limits.pair_limits)} deg{unjudged})")
    else:
        print(f'the plan crosses the limits at sample {first}, {t[first] - t[0]:.2f} s after its '
              f"start (pair {result['dominant_pair'][0]},{result['dominant_pair'][1]})")
    return 0
