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
Scan a build's reachable workspace for Omega pairs that stay below their limit over a locus.

Per Omega pair the fraction below the limit, and every pair whose Omega_ij stays below its
limit over a whole locus (one coordinate fixed on a grid value, e.g. psi = 0): exactly 0 by
design (< 1e-6 deg) or merely small; the paper's Omega rule stops the robot everywhere there.
Each with |det_jd| on it (non-zero: an AC locus, not a Type II singularity).

Grid: 25 x values over ds +- the longest q42 (within +-0.6 m), 25 z values from z_min to the
longest q42, 13 theta and 13 psi values over their bounds (0 included); a pose counts when its
four actuator lengths are inside the strokes and z >= z_min.
"""

from __future__ import annotations

import argparse
import json

from .common import (add_geometry_argument, add_pair_limits_argument, CliError, fmt,
                     format_table, load_robot, strokes_in_force)
from ..analysis.calibration import read_limits_yaml
from ..analysis.design import design_check
from ..kinematics import PAIR_LABELS, PAPER_DET_JD_LIMIT, PAPER_OMEGA_LIMIT_DEG
from ..monitoring.decision import Limits, LimitsError


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Declare the command's options."""
    add_geometry_argument(parser)
    parser.add_argument('--limits', metavar='FILE',
                        help='limits YAML (monitor params file: calibrate, import-geometry '
                        '--limits-out); the options below override it')
    parser.add_argument('--omega-limit-deg', type=float, default=None,
                        help='Omega limit (deg, default the --limits file or '
                        f'{PAPER_OMEGA_LIMIT_DEG})')
    parser.add_argument('--det-jd-limit', type=float, default=None,
                        help='|det_jd| limit for its fraction (m^2, default the --limits file '
                        f'or {PAPER_DET_JD_LIMIT})')
    add_pair_limits_argument(parser)
    parser.add_argument('--json', action='store_true', help='print the report as JSON')


def resolve_limits(args: argparse.Namespace) -> Limits:
    """Limits from the options over the --limits file over the paper's; CliError if bad."""
    try:
        base = read_limits_yaml(args.limits) if args.limits else None
        det = args.det_jd_limit if args.det_jd_limit is not None else (
            base.det_jd_limit if base else PAPER_DET_JD_LIMIT)
        omega = args.omega_limit_deg if args.omega_limit_deg is not None else (
            base.omega_limit_deg if base else PAPER_OMEGA_LIMIT_DEG)
        per_pair = args.omega_limits_deg or (base.omega_limits_deg if base else ())
        return Limits(det, omega, omega_limits_deg=tuple(per_pair))
    except (ValueError, LimitsError) as err:
        raise CliError(str(err)) from err


def run(args: argparse.Namespace) -> int:
    """Print the report (table or JSON); exit code 2 for bad limits."""
    limits = resolve_limits(args)
    robot = load_robot(args)
    report = design_check(robot, limits.omega_limit_deg, limits.det_jd_limit,
                          pair_limits_deg=limits.pair_limits)
    in_force = strokes_in_force(args, robot)
    report['strokes'] = in_force.as_dict()
    if args.json:
        print(json.dumps(report, indent=2))
        return 0
    grid = report['grid']
    axes = ', '.join(f'{k} {v["min"]:.3g}..{v["max"]:.3g} x{v["points"]}'
                     for k, v in grid.items())
    print(f'{report["geometry"]}: {report["reachable_poses"]} reachable of '
          f'{report["grid_poses"]} grid poses ({axes})')
    print(in_force.text())
    if not report['reachable_poses']:
        print('no reachable pose on the grid: check the strokes (q_min, q_max) and z_min')
        return 0
    print(_pairs_table(report))
    print(f'|det_jd| (m^2) below {limits.det_jd_limit}: '
          f'{100 * report["det_jd_fraction_below"]:.1f}% of the reachable grid')
    loci = report['aligned_pairs']
    if not loci:
        print('no pair stays below its limit over a whole locus (one coordinate fixed)')
        return 0
    print(format_table(
        ['pair', 'locus', 'poses', 'Omega_max_deg', 'limit_deg', 'alignment', '|det_jd| min',
         '|det_jd| max', 'kind'],
        [[a['pair'], a['locus'], str(a['poses']), f"{a['omega_max_deg']:.3g}",
          f"{a['limit_deg']:g}" if a['judged'] else 'not judged', a['alignment'],
          fmt(a['det_jd_abs_min'], 4), fmt(a['det_jd_abs_max'], 4), a['kind']] for a in loci]))
    for a in loci:
        print(_verdict(a))
    return 0


def _pairs_table(report: dict) -> str:
    rows = []
    for lab in PAIR_LABELS:
        entry = report['pairs'][lab]
        below = entry['fraction_below']
        rows.append([lab, 'not judged' if below is None else fmt(100 * below, 1),
                     f"{report['omega_limits_deg'][lab]:g}", fmt(entry['omega_min_deg'], 4)])
    return format_table(['pair', '% below limit', 'limit_deg', 'Omega_min_deg'], rows)


def _verdict(a: dict) -> str:
    """One sentence per locus: what the Omega rule does there."""
    what = ('aligned by design' if a['alignment'] == 'exact'
            else f"below its limit {a['limit_deg']:g} deg")
    head = (f"pair {a['pair']} {what} over all of {a['locus']} ({a['poses']} grid poses, "
            f"Omega_{a['pair']} <= {a['omega_max_deg']:.3g} deg, |det_jd| "
            f"{a['det_jd_abs_min']:.3g}..{a['det_jd_abs_max']:.3g} m^2)")
    if not a['judged']:
        return head + ': not judged (limit 0), so it stops nothing'
    return (head + ': the Omega rule stops the robot at every pose there; '
            'see docs/kinematics.md before leaving the pair out (omega_limits_deg 0 = not '
            'judged)')
