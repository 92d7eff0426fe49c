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
Per-sample indices of a recorded trajectory.

Smoothed measured poses next to the reference, minima, dominant pair, AC points, assembly
mode, and where the monitor would have stopped.
"""

from __future__ import annotations

import argparse
import csv
import json
import math

from .common import (add_geometry_argument, add_limits_arguments, CliError, fmt, format_table,
                     load_robot)
from ..analysis.analyze import Analysis, analyze
from ..analysis.recording import load_recording
from ..kinematics import PAIR_LABELS
from ..monitoring.decision import Limits, LimitsError


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument('bag', nargs='+', help='rosbag2 bag folder(s)')
    parser.add_argument('--csv', metavar='OUT', help='write per-sample indices to this CSV '
                        '(one bag only)')
    parser.add_argument('--json', action='store_true', help='print the summaries as JSON')
    add_limits_arguments(parser)
    add_geometry_argument(parser)


def limits_from(args: argparse.Namespace) -> Limits:
    try:
        return Limits(args.det_jd_limit, args.omega_limit_deg,
                      omega_limits_deg=tuple(getattr(args, 'omega_limits_deg', None) or ()))
    except LimitsError as err:
        raise CliError(str(err)) from err


def write_csv(path: str, a: Analysis) -> None:
    ref = a.reference
    with open(path, 'w', newline='') as fh:
        w = csv.writer(fh)
        w.writerow(['sample', 't_s', 'x', 'z', 'theta_deg', 'psi_deg', 'det_jd',
                    *(f'omega_{lab}_deg' for lab in PAIR_LABELS), 'dominant_pair', 'class',
                    'level', 'ref_det_jd', 'ref_omega_min_deg', 'before_loss'])
        for k in range(len(a.t)):
            x = a.measured.pose[k]
            has_ref = ref is not None and k < len(ref.det_jd)
            w.writerow([k, f'{a.t[k]:.3f}', f'{x[0]:.6f}', f'{x[1]:.6f}',
                        f'{math.degrees(x[2]):.4f}', f'{math.degrees(x[3]):.4f}',
                        f'{a.measured.det_jd[k]:.6f}',
                        *(f'{v:.4f}' for v in a.measured.omega_deg[k]),
                        '{}{}'.format(*a.measured.dominant_pair[k]), a.classes[k].value,
                        a.levels[k].name, f'{ref.det_jd[k]:.6f}' if has_ref else '',
                        f'{ref.omega_min_deg[k]:.4f}' if has_ref else '', int(k < a.valid)])


def _omega_text(limits: Limits) -> str:
    if not limits.omega_limits_deg:
        return f'{limits.omega_limit_deg} deg'
    text = ' '.join(f'{lab}:{v:g}' for lab, v in zip(PAIR_LABELS, limits.pair_limits))
    return f"per pair {text} deg (pair(s) {', '.join(limits.unjudged_pairs) or 'none'} not judged)"


def execution_text(ex: dict) -> str:
    """'complete', 'stops at sample N' or '-' from a controller execution report."""
    if not ex:
        return '-'
    if ex.get('result') == 'stopped':
        return f"stops at sample {ex.get('stopped_at_sample')}"
    return str(ex.get('result', '-'))


def run(args: argparse.Namespace) -> int:
    robot = load_robot(args)
    limits = limits_from(args)
    if args.csv and len(args.bag) != 1:
        raise CliError('--csv takes one bag')
    analyses = [analyze(load_recording(b), robot, limits) for b in args.bag]
    if args.csv:
        write_csv(args.csv, analyses[0])
    if args.json:
        out = [a.summary for a in analyses]
        print(json.dumps(out[0] if len(out) == 1 else out, indent=2))
        return 0
    rows = []
    for a in analyses:
        s, r = a.summary, a.summary['reference'] or {}
        ex = s['execution'] or {}
        rows.append([
            s['bag'], str(s['samples']), fmt(s['det_jd_min'], 4), str(s['det_jd_min_sample']),
            fmt(s['omega_min_overall_deg'], 3), '{}{}'.format(*s['dominant_pair']),
            fmt(r.get('det_jd_min', math.nan), 4),
            fmt(r.get('omega_min_overall_deg', math.nan), 3),
            '-' if s['stop_sample'] is None else str(s['stop_sample']),
            str(s['ac_points']['count']), str(s['assembly_mode']['sign_changes'] or '-'),
            execution_text(ex),
            '-' if s['approach']['lead_time_s'] is None else fmt(s['approach']['lead_time_s'], 2),
            str(s['approach']['false_warnings']),
        ])
    print(format_table(['bag', 'samples', 'det_min', 'at', 'Omin_deg', 'pair', 'ref_det_min',
                        'ref_Omin', 'stop_at', 'AC', 'sign_chg', 'execution', 'lead_s',
                        'false_warn'], rows))
    print(f'limits: |det_jd| {limits.det_jd_limit}, Omega {_omega_text(limits)}; measured = '
          'Loess-smoothed mocap at 0.1 s, minima before any loss of control; lead_s = PREDICTED '
          'warning before the stop and false_warn = warnings with no stop within the horizon, '
          'both on the recorded poses as the live monitor sees them')
    return 0
