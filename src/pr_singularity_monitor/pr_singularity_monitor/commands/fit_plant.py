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
Fit plant A (delay + first-order lag + bias per actuator) to one of the builders' replay logs.

FOLDER holds ref_qinde_*, mod_qind_* (the reference the controller was given) and med_qind_*
(the encoders), row for row every 10 ms, as their replay/CF1_V1 does. Prints the fit, its
residuals and the tracking error of the simulated encoders against theirs; `simulate
--plant-a-fit FOLDER` runs with it. Nothing of theirs is copied or shipped.
"""

from __future__ import annotations

import argparse
import json

from .common import CliError, format_table
from ..kinematics import ACTUATORS
from ..sim import plant_fit


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument('folder', help='replay log folder (ref_qinde_*, mod_qind_*, med_qind_*)')
    parser.add_argument('--rows', type=int, default=None,
                        help='rows to fit (default: those before the applied reference first '
                        'leaves the reference)')
    parser.add_argument('--json', action='store_true')


def run(args: argparse.Namespace) -> int:
    if args.rows is not None and args.rows < 100:
        raise CliError(f'--rows must be >= 100, got {args.rows}')
    try:
        fit = plant_fit.fit_log(args.folder, args.rows)
        error = plant_fit.tracking_error(fit, args.folder)
    except (ValueError, OSError) as err:
        raise CliError(str(err)) from err
    result = {
        'files': list(fit.files), 'rows_fitted': fit.rows, 'rows': fit.total_rows,
        'actuators': {name: {**a._asdict(), 'sim_rms_m': e[0], 'sim_max_m': e[1]}
                      for name, a, e in zip(ACTUATORS, fit.actuators, error)}}
    if args.json:
        print(json.dumps(result, indent=2))
        return 0
    print(f"{', '.join(fit.files)}: rows 1-{fit.rows} of {fit.total_rows} fitted")
    print(format_table(
        ['actuator', 'delay ms', 'tau ms', 'bias mm', 'resid rms mm', 'resid max mm',
         'no model rms mm'],
        [[name, f'{a.delay_s * 1000:.0f}', f'{a.tau_s * 1000:.0f}', f'{a.bias_m * 1000:.3f}',
          f'{a.rms_m * 1000:.3f}', f'{a.max_m * 1000:.3f}', f'{a.rms_raw_m * 1000:.3f}']
         for name, a in zip(ACTUATORS, fit.actuators)]))
    return 0
