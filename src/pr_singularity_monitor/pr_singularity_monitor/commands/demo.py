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
The main job: the paper's published poses, the report and a replayed singular trajectory.

The paper's published poses, the benchmark report on the shipped bags, and a singular
trajectory replayed through the monitor node.

1. The indices at the paper's published end poses next to its numbers.
2. The report (calibration on TT, verification on VT, ACT) on the shipped SYNTHETIC bags.
3. A singular trajectory (default TT2) replayed through the real monitor node: where it
   stopped.
"""

from __future__ import annotations

import argparse
import math
import pathlib
import typing

import numpy as np

from .common import add_geometry_argument, CliError, fmt, format_table, load_robot
from .report import build_report
from ..bagio import JOINT_STATES_TOPIC, POSE_TOPIC
from ..kinematics import Robot
from ..monitoring.decision import Reason
from ..monitoring.pose_input import stamp_seconds
from ..paper import PUBLISHED_END_POSES
from ..paper import SAMPLE_PERIOD_S

DEMO_PARAMS = {'pose_timeout_s': 0.25, 'joint_state_timeout_s': 0.25, 'max_sample_age_s': 0.25}
"""Monitor timeouts for the demo: this kind of shared machine shows scheduling stalls of up to
~60 ms even when idle (measured; see docs/performance.md), which the 50 ms / 100 ms defaults
would report as stale input. (The replay pipeline itself subscribes reliably with a deep queue
and re-stamps the recording to the present: nothing is dropped, every sample is judged live.)"""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_geometry_argument(parser)
    parser.add_argument('--bags', default='bags',
                        help='folder of the shipped bags (default: bags)')
    parser.add_argument('--out', default='out', help='report folder (default: out)')
    parser.add_argument('--replay', default='TT2', help='bag replayed through the monitor')
    parser.add_argument('--rate', type=float, default=2.0, help='replay rate factor (default 2)')


def published_pose_table(robot: Robot) -> str:
    poses = np.array([[p.x, p.z, math.radians(p.theta_deg), math.radians(p.psi_deg)]
                      for p in PUBLISHED_END_POSES])
    ind = robot.indices(poses)
    classes = robot.classify(poses)
    rows = []
    for k, p in enumerate(PUBLISHED_END_POSES):
        rows.append([
            p.name, f'{p.x:.4f}', f'{p.z:.4f}', f'{p.theta_deg:.2f}', f'{p.psi_deg:.2f}',
            fmt(ind.det_jd[k], 4), '-' if p.det_jd is None else f'{p.det_jd:.4f}',
            fmt(ind.omega_deg[k, 5], 3), '-' if p.omega34_deg is None else f'{p.omega34_deg:.2f}',
            '{}{}'.format(*ind.dominant_pair[k]), fmt(ind.omega_min_deg[k], 3),
            fmt(ind.linear_gap[k], 4), classes[k].value,
        ])
    header = ['pose', 'x_m', 'z_m', 'theta_deg', 'psi_deg', 'det_jd', 'paper', 'O34_deg',
              'paper', 'pair', 'Omin_deg', 'gap', 'class']
    return format_table(header, rows)


def replay_demo(bag: pathlib.Path, rate: float, geometry: str | None,
                incident_dir: pathlib.Path) -> str:
    """
    Replay one bag through the monitor node with the incident recorder beside it.

    Say where the stop rose, why, and which incident bag it left.
    """
    from rclpy.parameter import Parameter

    from ..nodes.incident_recorder import IncidentRecorderNode
    from ..nodes.pipeline import replay_through_monitor

    params = dict(DEMO_PARAMS)
    if geometry:
        params['geometry_file'] = geometry
    recorders: list[IncidentRecorderNode] = []

    def recorder(context: typing.Any) -> list:
        recorders.append(IncidentRecorderNode(context=context, parameter_overrides=[
            Parameter('incident_dir', value=str(incident_dir))]))
        return recorders

    statuses = replay_through_monitor(bag, rate=rate, monitor_params=params,
                                      topics=(POSE_TOPIC, JOINT_STATES_TOPIC),
                                      extra_nodes=recorder, drain_s=2.2,
                                      on_end=lambda: recorders[0].on_timer(flush=True)).statuses
    if not statuses:
        return f'{bag.name}: the monitor published no status'
    t0 = _stamp(statuses[0])
    lines = [f'{bag.name}: {len(statuses)} poses replayed at {rate}x through the monitor node']
    stops = [s.stop for s in statuses]
    k = first_latched_stop(stops)
    if k is None:
        lines.append('the monitor never raised the stop after start-up')
        return '\n'.join(lines)
    singular = first_singular(statuses, k)
    if singular != k:
        lines.append(f'first stop at pose {k}, not a singular one: {statuses[k].reason_text} '
                     "(a stall of this machine longer than the demo's input timeouts latches a "
                     'stale-input stop, as the rules say it must)')
    if singular is None:
        lines.append('no pose after it was judged below the limits')
    else:
        s = statuses[singular]
        t = _stamp(s) - t0
        lines.append(f'singular stop at pose {singular} (t = {t:.3f} s, reference sample '
                     f'{int(t / SAMPLE_PERIOD_S)}): det_jd {s.det_jd:.5f} (limit '
                     f'{s.limits.det_jd_limit}), Omega_{s.dominant_pair[0]},'
                     f'{s.dominant_pair[1]} {s.omega_min_deg:.3f} deg (limit '
                     f'{s.limits.omega_limit_deg}); {s.reason_text}')
    lines.append(f'stop still latched at the last pose: {stops[-1]}')
    for folder in recorders[0].written:
        lines.append(f'incident bag (5 s before to 2 s after the stop; replay it with the '
                     f'replay node or `analyze`): {folder}')
    if not recorders[0].written:
        lines.append('no incident bag was written (see the log above)')
    return '\n'.join(lines)


SINGULAR = int(Reason.DET_BELOW_LIMIT | Reason.OMEGA_BELOW_LIMIT | Reason.AC_POINT)
"""Reason bits of a pose judged at or past the singularity limits."""


def first_singular(statuses: typing.Sequence[typing.Any], start: int) -> int | None:
    """Index of the first status from start on whose own sample was judged singular."""
    return next((k for k in range(start, len(statuses)) if statuses[k].reason & SINGULAR), None)


def first_latched_stop(stops: list[bool]) -> int | None:
    """Index of the first stop after the start-up stop (no data yet) cleared, or None."""
    try:
        cleared = stops.index(False)
        return stops.index(True, cleared)
    except ValueError:
        return None


def _stamp(status) -> float:
    return stamp_seconds(status.header.stamp)


def run(args: argparse.Namespace) -> int:
    robot = load_robot(args)
    bags = pathlib.Path(args.bags)
    replay = bags / args.replay
    if not (replay / 'metadata.yaml').is_file():
        raise CliError(f'no bag {replay}; run from the project folder or pass --bags')
    print("1. Singularity indices at the paper's published end poses (Tables 3, 4, 6; sec. 3.6)")
    print("   det_jd = det(dq/dX); O34 = Omega_3,4 (deg); paper = the paper's theoretical value\n")
    print(published_pose_table(robot))
    print(f'\n2. The benchmark on the shipped bags in {bags} (SYNTHETIC: simulated, not recorded '
          'on the robot)')
    report = build_report(bags, pathlib.Path(args.out), robot)
    print(_report_summary(report))
    print(f'   full report: {report}')
    print(f'\n3. Replay of {replay} (SYNTHETIC) through the monitor node, paper limits, '
          f"input timeouts {DEMO_PARAMS['pose_timeout_s']} s")
    print(replay_demo(replay, args.rate, args.geometry, pathlib.Path(args.out) / 'incidents'))
    return 0


def _report_summary(report: pathlib.Path) -> str:
    """Return the limits and verification lines of the report."""
    keep = [line for line in report.read_text().splitlines()
            if line.startswith(('Limits', '3 verification', 'No VT')) or 'Verification **' in line]
    return '\n'.join(keep)
