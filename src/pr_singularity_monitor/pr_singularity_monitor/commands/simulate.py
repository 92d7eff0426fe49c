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
Simulate whole sessions in closed loop: references through contenders, plant and monitor.

SYNTHETIC: a model of the robot (docs/simulation.md). REFERENCE: the builders' ref_cart_* or
ref_qinde_* files (one row per 10 ms), a bag of ours, or a CSV with a header
t_s,x_m,z_m,theta_rad,psi_rad or t_s,q13_m,q23_m,q33_m,q42_m. Writes
DIR/<reference>/<contender>/seed<k>.csv per run and DIR/summary.json; --compare adds
DIR/compare.md and plots. Every reference is read and checked before anything is written.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import pathlib
import tempfile
import typing

from .check_trajectory import load_limits
from .common import (add_geometry_argument, add_pair_limits_argument, CliError, json_number,
                     load_robot, strokes_in_force)
from .. import contenders
from ..analysis import strokes
from ..monitoring.arithmetic import CORES
from ..sim import plant_fit
from ..sim.measurement import default_resolution
from ..sim.plants import PlantAParams, PlantBParams
from ..sim.references import BadReference, read_reference, Reference
from ..sim.session import csv_lines, Session, SessionConfig


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument('references', nargs='+', metavar='REFERENCE',
                        help='ref_cart_* / ref_qinde_* file, bag, or CSV with a header')
    add_geometry_argument(parser)
    parser.add_argument('--limits', help="limits YAML (default: the paper's 0.015 / 1.80 deg)")
    add_pair_limits_argument(parser)
    parser.add_argument('--plant', choices=('A', 'B'), default='A',
                        help='A: delay + lag + bias fitted to their replay log (default); '
                        'B: their PID on a mass + friction actuator')
    parser.add_argument('--plant-a-fit', metavar='FOLDER',
                        help='plant A fitted to this replay log folder instead of the defaults')
    parser.add_argument('--m-eff-kg', type=float, default=PlantBParams.m_eff_kg,
                        help=f'plant B: effective mass per actuator (default '
                        f'{PlantBParams.m_eff_kg}, an assumption)')
    parser.add_argument('--gains', choices=('3ups', '5p'), default=None,
                        help="plant B: their PID gain set (default: the build's, by its name)")
    parser.add_argument('--contender', action='append', default=None,
                        choices=sorted(contenders.FACTORIES),
                        help='repeatable (default: none)')
    parser.add_argument('--seeds', type=int, default=1, help='runs per contender (seeds 0..N-1)')
    parser.add_argument('--noise-mm', type=float, default=0.1,
                        help='motion capture noise, 1 sigma, x and z (mm; default 0.1)')
    parser.add_argument('--noise-deg', type=float, default=0.05,
                        help='motion capture noise, 1 sigma, theta and psi (deg; default 0.05)')
    parser.add_argument('--latency-ms', type=float, default=0.0,
                        help='motion capture latency (ms; default 0)')
    parser.add_argument('--on-stop', choices=('halt', 'continue'), default='halt',
                        help='halt: a latched stop ends the session (default); continue: reset '
                        'when the monitor allows and count the next one')
    parser.add_argument('--core', choices=CORES, default=CORES[0],
                        help="the monitor's per-sample arithmetic (default %(default)s)")
    parser.add_argument('--compare', action='store_true',
                        help='also write compare.md (contenders side by side) and plots')
    parser.add_argument('--out', required=True, metavar='DIR', help='output folder')


def _session_config(args: argparse.Namespace, robot: typing.Any) -> SessionConfig:
    for name in ('noise_mm', 'noise_deg', 'latency_ms', 'm_eff_kg'):
        value = getattr(args, name)
        if not (value == value and 0 <= value < 1e6) or (name == 'm_eff_kg' and value <= 0):
            raise CliError(f"--{name.replace('_', '-')} must be a finite number "
                           f"{'> 0' if name == 'm_eff_kg' else '>= 0'}, got {value}")
    if args.seeds < 1:
        raise CliError(f'--seeds must be >= 1, got {args.seeds}')
    plant_a = PlantAParams()
    if args.plant_a_fit:
        try:
            fit = plant_fit.fit_log(args.plant_a_fit)
        except (ValueError, OSError) as err:
            raise CliError(str(err)) from err
        plant_a = PlantAParams(tuple(a.delay_s for a in fit.actuators),
                               tuple(a.tau_s for a in fit.actuators),
                               tuple(a.bias_m for a in fit.actuators))
    gains = args.gains or ('5p' if '5p' in robot.geometry.name.lower() else '3ups')
    return SessionConfig(plant=args.plant, plant_a=plant_a,
                         plant_b=dataclasses.replace(PlantBParams(), gains=gains,
                                                     m_eff_kg=args.m_eff_kg),
                         noise_m=args.noise_mm / 1000.0, noise_deg=args.noise_deg,
                         latency_s=args.latency_ms / 1000.0, on_stop=args.on_stop,
                         core=args.core)


def _write_atomic(path: pathlib.Path, lines: typing.Iterable[str]) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix='.' + path.name)
    try:
        with os.fdopen(fd, 'w') as fh:
            for line in lines:
                fh.write(line + '\n')
        os.replace(tmp, path)
    except BaseException:
        pathlib.Path(tmp).unlink(missing_ok=True)
        raise


def _stems(refs: list[Reference]) -> list[str]:
    """Output folder names: the file stems, made unique."""
    seen: dict[str, int] = {}
    out = []
    for ref in refs:
        n = seen.get(ref.name, 0)
        seen[ref.name] = n + 1
        out.append(ref.name if n == 0 else f'{ref.name}-{n + 1}')
    return out


def run(args: argparse.Namespace) -> int:
    robot = load_robot(args)
    in_force = strokes_in_force(args, robot)
    limits = load_limits(args)
    config = _session_config(args, robot)
    names = args.contender or ['none']
    refs = []
    for path in args.references:
        try:
            refs.append(read_reference(path, robot))
        except BadReference as err:
            raise CliError(str(err)) from err
    out = pathlib.Path(args.out)
    print(in_force.text())
    res, res_source = default_resolution(robot.geometry.name)
    print(f"plant {config.plant}; encoders {', '.join(f'{v * 1e6:.3g}' for v in res)} um "
          f'({res_source}); mocap noise {args.noise_mm:g} mm / {args.noise_deg:g} deg, latency '
          f'{args.latency_ms:g} ms. SYNTHETIC: a model of the robot')
    runs = []
    for ref, stem in zip(refs, _stems(refs)):
        past = strokes.past_strokes(ref.q, robot.geometry.q_min, robot.geometry.q_max)
        if past['samples']:
            print(f'{ref.path}: ' + '; '.join(strokes.describe(past)))
        for name in names:
            for seed in range(args.seeds):
                session = Session(robot, ref, contenders.FACTORIES[name], limits, config, seed)
                rows = session.run()
                _write_atomic(out / stem / name / f'seed{seed}.csv', csv_lines(rows))
                summary = {'reference': ref.path, 'contender': name, 'seed': seed,
                           'plant': config.plant, **session.summary(rows),
                           'reference_past_strokes': past['samples']}
                runs.append({k: json_number(v) if isinstance(v, float) else v
                             for k, v in summary.items()})
                print(_line(stem, summary))
    _write_atomic(out / 'summary.json', json.dumps({'runs': runs}, indent=1).splitlines())
    if args.compare:
        from ..sim import compare

        _write_atomic(out / 'compare.md', compare.table(runs).splitlines())
        compare.plots(out, refs, _stems(refs), names, runs, limits)
    print(f'wrote {len(runs)} run(s) to {out}')
    return 0


def _line(stem: str, s: dict[str, typing.Any]) -> str:
    stop = f"stop at {s['first_stop_s']:.2f} s" if s['stops'] else 'no stop'
    done = f"completed in {s['completion_s']:.2f} s" if s['completed'] else 'not completed'
    return (f"{stem} {s['contender']} seed {s['seed']}: {stop}, {done}, "
            f"{s['samples_below_limit']} physical samples below the limits, "
            f"loss of control {'YES' if s['loss_of_control'] else 'no'}, "
            f"max deviation {s['dev_q_max_mm']:.2f} mm")
