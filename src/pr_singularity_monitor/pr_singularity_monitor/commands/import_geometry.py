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
Write our geometry YAML from the builders' config_params.yaml (one robot, one config).

Their 11-vector (R1 R2 R3 ds beta_FB beta_FC Rm1 Rm2 Rm3 beta_MB beta_MC, m and rad) becomes
the base and platform of our file; the actuator strokes are their q_lim unless --strokes says
otherwise (their q_lim are their software limits: references run on the real robot go past
them), and the file and the printed line say which. FILE may also be a params file holding
only robot_config_params: then --strokes is required. The result is usable by `--geometry` of
every tool and by the monitor's `geometry_file`. An unknown robot or config is exit code 2 with
one line listing what the file holds.

--sing sing.yaml --limits-out L.yaml also writes their own thresholds for that robot and config
(lmin_FJac as det_jd_limit, lmin_Ang_OTS as omega_limit_deg) as a limits file that `--limits`
and the monitor's --params-file read, its provenance in calibration_source. Where their value is
0 (their evader off: robot_5p) no limit exists: exit code 2 and nothing written, unless
--det-jd-limit / --omega-limit-deg / --omega-limits-deg give one.
"""

from __future__ import annotations

import argparse
import pathlib
import typing

from .common import add_pair_limits_argument, add_strokes_argument, CliError
from ..analysis.calibration import PAIRS_ORDER, write_params_yaml
from ..analysis.strokes import Strokes
from ..importers import pr4dof_config, pr4dof_sing
from ..monitoring.decision import Limits, LimitsError


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Declare the command's options."""
    parser.add_argument('file', type=pathlib.Path, metavar='FILE',
                        help='their config_params.yaml (pr_bringup/config), or a params file '
                        'with robot_config_params')
    parser.add_argument('--robot', metavar='NAME',
                        help='robot entry, e.g. robot_3ups_rpu or robot_5p (needed for '
                        'config_params.yaml)')
    parser.add_argument('--config', type=int, metavar='N',
                        help='configuration number of that robot (their general.yaml config)')
    parser.add_argument('--out', required=True, type=pathlib.Path, metavar='OUT.yaml',
                        help='geometry file to write')
    add_strokes_argument(parser, "the robot's q_lim in FILE")
    parser.add_argument('--sing', type=pathlib.Path, metavar='SING.yaml',
                        help='their sing.yaml: thresholds of --robot, --config for --limits-out')
    parser.add_argument('--limits-out', type=pathlib.Path, metavar='L.yaml',
                        help='also write the limits file (monitor params file)')
    parser.add_argument('--det-jd-limit', type=float, metavar='M2',
                        help='det_jd limit for --limits-out (m^2), over sing.yaml lmin_FJac')
    parser.add_argument('--omega-limit-deg', type=float, metavar='DEG',
                        help='Omega limit for --limits-out (deg), over sing.yaml lmin_Ang_OTS')
    add_pair_limits_argument(parser)


def run(args: argparse.Namespace) -> int:
    """Write the geometry (and limits) file; exit code 2 for bad input, nothing written then."""
    build = pr4dof_config.import_build(args.file, args.robot, args.config, args.strokes)
    limits = limits_file(args) if args.limits_out else None
    if limits is None and (args.sing or args.det_jd_limit is not None
                           or args.omega_limit_deg is not None or args.omega_limits_deg):
        raise CliError('--sing and the limit options are for --limits-out L.yaml')
    g = build.geometry
    _write(args.out, pr4dof_config.geometry_yaml(g, build.source, build.strokes_source))
    print(f'wrote {args.out}: {build.source} (ds {g.ds:g} m)')
    print(Strokes(g.q_min, g.q_max, build.strokes_source).text()
          + ('' if args.strokes else '; their software limits, override with --strokes'))
    if limits is not None:
        params, provenance, header = limits
        write_params_yaml(args.limits_out, params, provenance, header)
        per_pair = params.get('omega_limits_deg')
        print(f"wrote {args.limits_out}: det_jd_limit {params['det_jd_limit']:g} m^2 "
              f"({provenance['det_jd_limit_from']}), omega_limit_deg "
              f"{params['omega_limit_deg']:g} deg ({provenance['omega_limit_deg_from']})"
              + (f', omega_limits_deg {per_pair}' if per_pair else ''))
    return 0


def _write(path: pathlib.Path, text: str) -> None:
    try:
        path.write_text(text)
    except OSError as err:
        raise CliError(f'cannot write {path}: {err.strerror}') from err


def limits_file(args: argparse.Namespace) -> tuple[dict, dict, str]:
    """
    (params, provenance, header) of --limits-out: the options over sing.yaml's values.

    CliError when a value is 0 or missing (no limit exists) or the monitor would refuse it.
    """
    theirs = None
    if args.sing:
        if args.robot is None or args.config is None:
            raise CliError('--sing needs --robot and --config (whose thresholds to take)')
        theirs = pr4dof_sing.read_sing(args.sing, args.robot, args.config)
    det, det_from = _pick(args.det_jd_limit, '--det-jd-limit', theirs, 'lmin_FJac')
    per_pair = tuple(args.omega_limits_deg or ())
    omega, omega_from = _pick(args.omega_limit_deg, '--omega-limit-deg', theirs, 'lmin_Ang_OTS')
    if not omega and per_pair:
        omega, omega_from = max(per_pair), 'the largest of --omega-limits-deg'
    missing = [name for name, v in (('det_jd_limit', det), ('omega_limit_deg', omega)) if not v]
    if missing:
        where = (f'{theirs.file} sets {theirs.robot} config {theirs.config} lmin_FJac '
                 f'{theirs.det_jd_limit:g}, lmin_Ang_OTS {theirs.omega_limit_deg:g}'
                 + (' (0: their evader is off)' if 0.0 in theirs[:2] else '')
                 if theirs else 'no --sing given')
        raise CliError(f"no limit exists for {', '.join(missing)}: {where}; nothing written. "
                       'Give --det-jd-limit and --omega-limit-deg (or --omega-limits-deg) to '
                       'write limits of your own, or leave out --limits-out')
    try:
        Limits(det, omega, omega_limits_deg=per_pair)
    except LimitsError as err:
        raise CliError(f'the monitor would refuse these limits: {err}') from err
    params: dict[str, typing.Any] = {'det_jd_limit': float(det), 'omega_limit_deg': float(omega)}
    if per_pair:
        params['omega_limits_deg'] = [float(v) for v in per_pair]
    from_sing = sum(bool(theirs) and src.startswith(theirs.file) for src in (det_from, omega_from))
    method = ("the builders' sing.yaml thresholds (their evaders' lmin_FJac, lmin_Ang_OTS)",
              "partly the builders' sing.yaml thresholds, partly given to import-geometry",
              'given to import-geometry')[2 - from_sing]
    provenance: dict[str, typing.Any] = {
        'method': method + ', not calibrated here', 'det_jd_limit_from': det_from,
        'omega_limit_deg_from': omega_from, 'geometry': args.out.name}
    if theirs:
        provenance.update({'sing_file': theirs.file, 'robot': theirs.robot,
                           'config': theirs.config, 'lmin_FJac': theirs.det_jd_limit,
                           'lmin_Ang_OTS': theirs.omega_limit_deg})
    if per_pair:
        provenance['omega_limits_deg_from'] = '--omega-limits-deg'
        provenance['unjudged_pairs'] = [lab for lab, v in zip(PAIRS_ORDER, per_pair) if not v]
    what = (f'{theirs.file}, {theirs.robot} config {theirs.config}' if from_sing == 2 else
            f'{theirs.file}, {theirs.robot} config {theirs.config} and the command line'
            if from_sing else 'the command line')
    header = (f'# Written by `python -m pr_singularity_monitor import-geometry --limits-out`: '
              f'limits from\n# {what} (see calibration_source), for the geometry '
              f'{args.out.name}.\n# Not calibrated by this project (paper sec. 4.2: '
              '`calibrate`).\n')
    return params, provenance, header


def _pick(given: float | None, option: str, theirs: pr4dof_sing.SingLimits | None,
          key: str) -> tuple[float, str]:
    """Return the option's value if given, else sing.yaml's (0.0 when neither), and whence."""
    if given is not None:
        return given, option
    if theirs is None:
        return 0.0, 'none'
    value = theirs.det_jd_limit if key == 'lmin_FJac' else theirs.omega_limit_deg
    return value, f'{theirs.file} {theirs.robot} {key} {theirs.config}'
