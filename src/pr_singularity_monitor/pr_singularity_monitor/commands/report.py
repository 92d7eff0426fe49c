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
One Markdown report of the whole benchmark on a folder of bags.

Calibration on the TT bags (Table 5), verification on the VT bags (Table 6), the ACT bags,
figures, next to the paper.
"""

from __future__ import annotations

import argparse
import datetime
import pathlib

from .analyze import execution_text
from .common import add_geometry_argument, CliError, fmt, load_robot
from .plot import make_figures
from ..analysis.analyze import analyze
from ..analysis.calibration import calibrate, verify
from ..analysis.minima import trajectory_minima
from ..analysis.recording import load_recording
from ..monitoring.decision import Limits
from ..paper import PAPER_LIMITS, TABLE5, TABLE6
from ..sim.bags import is_synthetic


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument('--bags', default='bags', help='folder with TT*, VT*, ACT* bags')
    parser.add_argument('--out', required=True, help='output folder (report.md + figures)')
    add_geometry_argument(parser)


def md_table(header: list[str], rows: list[list[str]]) -> str:
    """Build a Markdown table; a '|' inside a cell (as in |J_D|) is escaped."""
    def cells(values: list[str]) -> str:
        return '| ' + ' | '.join(v.replace('|', '\\|') for v in values) + ' |'
    lines = [cells(header), '|' + '---|' * len(header)]
    lines += [cells(r) for r in rows]
    return '\n'.join(lines)


def build_report(bag_dir: pathlib.Path, out: pathlib.Path, robot) -> pathlib.Path:
    groups = {fam: sorted(p for p in bag_dir.glob(f'{fam}[0-9]*') if p.is_dir())
              for fam in ('TT', 'VT', 'ACT')}
    if not groups['TT']:
        raise CliError(f'no TT* bags in {bag_dir}')
    synthetic = all(is_synthetic(p) for ps in groups.values() for p in ps)
    tt = [analyze(load_recording(p), robot, Limits()) for p in groups['TT']]
    tt_min = [trajectory_minima(a) for a in tt]
    cal = calibrate(tt_min)
    limits = Limits(cal.det_jd_limit, cal.omega_limit_deg)
    vt = [analyze(load_recording(p), robot, limits) for p in groups['VT']]
    vt_min = [trajectory_minima(a) for a in vt]
    ver = verify(vt_min, cal.det_jd_limit, cal.omega_limit_deg, cal.n_test) if vt else None
    act = [analyze(load_recording(p), robot, limits) for p in groups['ACT']]
    figures = make_figures([str(p) for ps in groups.values() for p in ps], out / 'figures',
                           robot, limits)

    paper5 = {r.name: r for r in TABLE5}
    rows5 = []
    for a, m in zip(tt, tt_min):
        ref = a.summary['reference'] or {}
        p = paper5.get(m.name)
        rows5.append([m.name, fmt(ref.get('det_jd_min', float('nan')), 4),
                      fmt(m.det_jd_min, 4),
                      fmt(ref.get('omega_min_overall_deg', float('nan')), 4),
                      fmt(m.omega_min_deg, 4),
                      execution_text(a.recording.execution or {}),
                      '-' if p is None else f'{p.det_theory:.4f} / {p.det_measured:.4f}',
                      ('-' if p is None
                       else f'{p.omega_theory_deg:.4f} / {p.omega_measured_deg:.4f}'),
                      '-' if p is None else p.execution])
    paper6 = {r.name: r for r in TABLE6}
    rows6 = []
    for a, m, v in zip(vt, vt_min, ver.verdicts if ver else []):
        ref = a.summary['reference'] or {}
        p = paper6.get(m.name)
        rows6.append([m.name, fmt(abs(ref.get('det_jd_min', float('nan'))), 4),
                      fmt(m.det_jd_min, 4),
                      fmt(ref.get('omega_min_overall_deg', float('nan')), 2),
                      fmt(m.omega_min_deg, 2),
                      'lost control' if v.lost_control else 'complete',
                      'pass' if v.det_rule_ok and v.omega_rule_ok else 'FAIL',
                      '-' if p is None else f'{p.det_theory:.4f} / {p.det_measured:.4f}',
                      ('-' if p is None
                       else f'{p.omega_theory_deg:.2f} / {p.omega_measured_deg:.2f}')])
    rows_act = []
    for a in act:
        s = a.summary
        end = s['assembly_modes']['end'] or {}
        rows_act.append([a.recording.name, fmt(s['det_jd_min'], 4),
                         fmt(s['omega_min_overall_deg'], 3),
                         str(s['ac_points']['count']),
                         str(s['assembly_mode']['sign_changes'] or '-'),
                         '-' if s['stop_sample'] is None else str(s['stop_sample']),
                         execution_text(a.recording.execution or {}),
                         f"{end.get('real', '-')} / {end.get('z_positive', '-')} / "
                         f"{end.get('feasible', '-')}"])
    notice = ("> **SYNTHETIC DATA.** Every bag in this report was produced by this project's "
              "simulator, not recorded on the real robot. Differences from the paper's numbers "
              'come from our simulated robot and our choice of trajectory parameters.\n'
              if synthetic else '')
    text = [
        '# Type II singularity benchmark report', '',
        f'Generated {datetime.date.today().isoformat()} by '
        f'`python -m pr_singularity_monitor report` from `{bag_dir}`.', '', notice,
        '## Calibration on the test trajectories (Table 5)', '',
        md_table(['trajectory', '|J_D|min theory', 'measured', 'Omega_min theory (deg)',
                  'measured', 'execution', 'paper |J_D| theory / measured',
                  'paper Omega theory / measured', 'paper execution'], rows5), '',
        f'Limits (mean of the minima, rounded as the paper does): '
        f'**|det_jd| {cal.det_jd_limit:.3f}**'
        f' (mean {cal.det_jd_mean:.4f}), **Omega {cal.omega_limit_deg:.2f} deg** (mean '
        f"{cal.omega_mean_deg:.4f}). The paper's: {PAPER_LIMITS[0]} and "
        f'{PAPER_LIMITS[1]:.2f} deg.',
        '',
        'Theory = the reference trajectory (signed det_jd at its minimum |det_jd|, smallest Omega '
        'over all pairs); measured = Loess-smoothed mocap at 0.1 s, up to the loss of control.',
        '',
        '## Verification (Table 6)', '',
        (md_table(['trajectory', '|J_D|min theory', 'measured', 'Omega_min theory (deg)',
                   'measured', 'execution', 'verdict', 'paper |J_D| theory / measured',
                   'paper Omega theory / measured'], rows6) if vt else 'No VT bags.'), '',
    ]
    if ver is not None:
        text += [f'{len(vt)} verification trajectories for n_TT = {cal.n_test} '
                 f'(protocol needs {ver.required}). |det_jd| limit '
                 f"{'holds' if ver.det_limit_ok else 'FAILS'}; Omega limit "
                 f"{'holds' if ver.omega_limit_ok else 'FAILS'}. Verification "
                 f"**{'PASSED' if ver.passed else 'FAILED'}**.", '']
        text += [f'- {p}' for p in ver.problems] + ['']
    text += ['## Assembly-change trajectories', '',
             (md_table(['trajectory', 'det_jd at min |det_jd|', 'Omega_min (deg)', 'AC samples',
                        'det sign changes at', 'monitor stop', 'execution',
                        'FK modes at the end: real / z > 0 / feasible'], rows_act)
              if act else 'No ACT bags.'), '',
             '## Figures', '']
    text += [f'![{f.stem}](figures/{f.name})' for f in figures]
    path = out / 'report.md'
    path.write_text('\n'.join(text) + '\n')
    return path


def run(args: argparse.Namespace) -> int:
    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    path = build_report(pathlib.Path(args.bags), out, load_robot(args))
    print(f'report written to {path}')
    return 0
