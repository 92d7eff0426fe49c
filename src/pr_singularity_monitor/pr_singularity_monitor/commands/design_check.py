# Copyright 2026 pr-singularity-monitor maintainers
# SPDX-License-Identifier: Apache-2.0
"""
Scan a build's reachable workspace for Omega pairs below the limit or aligned by design.

Per Omega pair the fraction below the limit, and the pairs the design keeps aligned
(Omega_ij < 1e-6 deg over a whole coordinate slice, e.g. psi = 0) with |det_jd| on them
(non-zero: an AC locus, not a Type II singularity).

Grid: 25 x values over ds +- the longest q42 (within +-0.6 m), 25 z values from z_min to the
longest q42, 13 theta and 13 psi values over their bounds (0 included); a pose counts when its
four actuator lengths are inside the strokes and z >= z_min.
"""

from __future__ import annotations

import argparse
import json

from .common import add_geometry_argument, CliError, fmt, format_table, load_robot
from ..analysis.design import design_check
from ..kinematics import PAIR_LABELS, PAPER_DET_JD_LIMIT, PAPER_OMEGA_LIMIT_DEG


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Declare the command's options."""
    add_geometry_argument(parser)
    parser.add_argument('--omega-limit-deg', type=float, default=PAPER_OMEGA_LIMIT_DEG,
                        help='Omega limit for the fractions (deg, default '
                        f'{PAPER_OMEGA_LIMIT_DEG})')
    parser.add_argument('--det-jd-limit', type=float, default=PAPER_DET_JD_LIMIT,
                        help='|det_jd| limit for its fraction (m^2, default '
                        f'{PAPER_DET_JD_LIMIT})')
    parser.add_argument('--json', action='store_true', help='print the report as JSON')


def run(args: argparse.Namespace) -> int:
    """Print the report (table or JSON); exit code 2 for bad limits."""
    if not (0.0 < args.omega_limit_deg < 90.0) or not args.det_jd_limit > 0.0:
        raise CliError('--omega-limit-deg must be in (0, 90) and --det-jd-limit > 0')
    robot = load_robot(args)
    report = design_check(robot, args.omega_limit_deg, args.det_jd_limit)
    if args.json:
        print(json.dumps(report, indent=2))
        return 0
    grid = report['grid']
    axes = ', '.join(f'{k} {v["min"]:.3g}..{v["max"]:.3g} x{v["points"]}'
                     for k, v in grid.items())
    print(f'{report["geometry"]}: {report["reachable_poses"]} reachable of '
          f'{report["grid_poses"]} grid poses ({axes})')
    if not report['reachable_poses']:
        print('no reachable pose on the grid: check the strokes (q_min, q_max) and z_min')
        return 0
    rows = [[lab, fmt(100 * report['pairs'][lab]['fraction_below'], 1),
             fmt(report['pairs'][lab]['omega_min_deg'], 4)] for lab in PAIR_LABELS]
    print(format_table(['pair', f'% below {args.omega_limit_deg} deg', 'Omega_min_deg'], rows))
    print(f'|det_jd| (m^2) below {args.det_jd_limit}: '
          f'{100 * report["det_jd_fraction_below"]:.1f}% of the reachable grid')
    if not report['aligned_pairs']:
        print('no pair is aligned by design on any grid slice')
        return 0
    print(format_table(['pair', 'locus', 'poses', '|det_jd| min', '|det_jd| max', 'kind'],
                       [[a['pair'], a['locus'], str(a['poses']), fmt(a['det_jd_abs_min'], 4),
                         fmt(a['det_jd_abs_max'], 4), a['kind']]
                        for a in report['aligned_pairs']]))
    pairs = sorted({a['pair'] for a in report['aligned_pairs']})
    print(f"pair(s) {', '.join(pairs)} aligned by design: the paper's Omega rule would stop the "
          'robot there; see docs/kinematics.md before judging them (omega_limits_deg 0 = not '
          'judged)')
    return 0
