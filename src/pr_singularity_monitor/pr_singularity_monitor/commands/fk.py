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
Forward kinematics: every real assembly mode for given actuator lengths (paper sec. 3.3).

Each with det_jd, Omega_min and feasibility. --pose takes q from the inverse kinematics first.
Lengths past the strokes are solved too, and said so (the strokes printed with their source).
"""

from __future__ import annotations

import argparse
import json
import math

import numpy as np

from .common import (add_geometry_argument, CliError, fmt, format_table, json_number, load_robot,
                     strokes_in_force)
from ..analysis import strokes


def add_arguments(parser: argparse.ArgumentParser) -> None:
    src = parser.add_mutually_exclusive_group(required=True)
    src.add_argument('--q', nargs=4, type=float, metavar=('Q13', 'Q23', 'Q33', 'Q42'),
                     help='actuator lengths (m)')
    src.add_argument('--pose', nargs=4, type=float, metavar=('X', 'Z', 'THETA_DEG', 'PSI_DEG'),
                     help='a pose whose IK lengths are used')
    parser.add_argument('--json', action='store_true')
    add_geometry_argument(parser)


def run(args: argparse.Namespace) -> int:
    robot = load_robot(args)
    if args.pose is not None:
        x, z, th, ps = args.pose
        q = robot.inverse([x, z, math.radians(th), math.radians(ps)])[0]
    else:
        q = np.array(args.q)
    sol = robot.forward(q, check_strokes=False)
    if sol.reason:
        raise CliError(sol.reason)
    records = [{'x': json_number(p[0]), 'z': json_number(p[1]),
                'theta_deg': json_number(math.degrees(p[2])),
                'psi_deg': json_number(math.degrees(p[3])), 'det_jd': json_number(d),
                'omega_min_deg': json_number(o), 'feasible': bool(f)}
               for p, d, o, f in zip(sol.poses, sol.det_jd, sol.omega_min_deg, sol.feasible)]
    if args.json:
        print(json.dumps(records, indent=2))
        return 0
    rows = [[fmt(r['x'], 4), fmt(r['z'], 4), fmt(r['theta_deg'], 2), fmt(r['psi_deg'], 2),
             fmt(r['det_jd'], 4), fmt(r['omega_min_deg'], 3), 'yes' if r['feasible'] else 'no']
            for r in records]
    print(format_table(['x_m', 'z_m', 'theta_deg', 'psi_deg', 'det_jd', 'Omin_deg', 'feasible'],
                       rows))
    print(f"q = {', '.join(f'{v:.4f}' for v in q)} m: {len(records)} real solutions, "
          f'{int(sol.feasible.sum())} feasible, '
          f"{sum(1 for r in records if r['z'] > 0)} with z > 0")
    g = robot.geometry
    print(strokes_in_force(args, robot).text())
    past = strokes.past_strokes(q[None, :], g.q_min, g.q_max)
    for r in past['runs']:
        print(f"q past the strokes: {r['actuator']} {r['side']} {r['limit_m']:g} m by "
              f"{r['max_mm']:.2f} mm")
    return 0
