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

"""Helpers shared by the sub-commands: errors, robot loading, JSON-safe records, tables."""

from __future__ import annotations

import argparse
import csv
import dataclasses
import math
import pathlib
import typing

import numpy as np

from ..analysis.strokes import file_source, Strokes, TABLE1_SOURCE
from ..kinematics import (Classification, Geometry, Indices, PAIR_LABELS, PAPER_DET_JD_LIMIT,
                          PAPER_OMEGA_LIMIT_DEG, Robot)


class CliError(Exception):
    """A user error that the command reports in one line (exit code 2)."""


STROKES_METAVAR = ('Q13_MIN', 'Q23_MIN', 'Q33_MIN', 'Q42_MIN',
                   'Q13_MAX', 'Q23_MAX', 'Q33_MAX', 'Q42_MAX')


def add_geometry_argument(parser: argparse.ArgumentParser) -> None:
    parser.add_argument('--geometry', metavar='FILE',
                        help='robot geometry YAML (default: the shipped Table 1 geometry)')
    add_strokes_argument(parser, "the geometry's")


def add_strokes_argument(parser: argparse.ArgumentParser, default: str) -> None:
    parser.add_argument('--strokes', nargs=8, type=float, metavar=STROKES_METAVAR,
                        help=f'actuator strokes q_min (4) then q_max (4), m (default: {default})')


def add_limits_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument('--det-jd-limit', type=float, default=PAPER_DET_JD_LIMIT,
                        help=f"|det_jd| stop limit (default {PAPER_DET_JD_LIMIT}, the paper's)")
    parser.add_argument('--omega-limit-deg', type=float, default=PAPER_OMEGA_LIMIT_DEG,
                        help=f'Omega stop limit, deg (default {PAPER_OMEGA_LIMIT_DEG})')
    add_pair_limits_argument(parser)


def add_pair_limits_argument(parser: argparse.ArgumentParser) -> None:
    parser.add_argument('--omega-limits-deg', type=float, nargs=6, default=None,
                        metavar=('L12', 'L13', 'L14', 'L23', 'L24', 'L34'),
                        help='per-pair Omega limits (deg), 0 = that pair is not judged; '
                        'default: --omega-limit-deg for all six')


def load_robot(args: argparse.Namespace) -> Robot:
    """Robot of --geometry (default Table 1), with --strokes over the file's strokes."""
    geometry = (Geometry.from_yaml(args.geometry) if getattr(args, 'geometry', None)
                else Geometry.default())
    given = getattr(args, 'strokes', None)
    if given:
        geometry = dataclasses.replace(geometry, q_min=tuple(given[:4]), q_max=tuple(given[4:]))
    return Robot(geometry)


def strokes_in_force(args: argparse.Namespace, robot: Robot) -> Strokes:
    """Return the robot's strokes and their source (--strokes, the geometry file, default)."""
    g = robot.geometry
    if getattr(args, 'strokes', None):
        source = '--strokes'
    elif getattr(args, 'geometry', None):
        source = file_source(args.geometry)
    else:
        source = TABLE1_SOURCE
    return Strokes(tuple(g.q_min), tuple(g.q_max), source)


def json_number(value: float) -> float | None:
    """Return a float for JSON: NaN and infinities become null (JSON has no such numbers)."""
    value = float(value)
    return value if math.isfinite(value) else None


def index_records(ind: Indices,
                  classes: typing.Sequence[Classification]) -> list[dict[str, typing.Any]]:
    """One JSON-ready object per pose, keys as documented in the README."""
    records = []
    for k, cls in enumerate(classes):
        x, z, theta, psi = ind.pose[k]
        records.append({
            'x': json_number(x),
            'z': json_number(z),
            'theta_deg': json_number(math.degrees(theta)),
            'psi_deg': json_number(math.degrees(psi)),
            'det_jd': json_number(ind.det_jd[k]),
            'det_jd_raw': json_number(ind.det_jd_raw[k]),
            'omega_deg': {lab: json_number(v) for lab, v in zip(PAIR_LABELS, ind.omega_deg[k])},
            'dominant_pair': [int(v) for v in ind.dominant_pair[k]],
            'omega_min_deg': json_number(ind.omega_min_deg[k]),
            'linear_gap': json_number(ind.linear_gap[k]),
            'q': [json_number(v) for v in ind.q[k]],
            'class': cls.value,
        })
    return records


def format_table(header: typing.Sequence[str], rows: typing.Iterable[typing.Sequence[str]]) -> str:
    """Right-aligned plain-text table."""
    body = [list(map(str, r)) for r in rows]
    widths = [max(len(h), *(len(r[c]) for r in body)) if body else len(h)
              for c, h in enumerate(header)]
    lines = ['  '.join(h.rjust(w) for h, w in zip(header, widths)),
             '  '.join('-' * w for w in widths)]
    lines += ['  '.join(v.rjust(w) for v, w in zip(r, widths)) for r in body]
    return '\n'.join(lines)


def fmt(value: float, digits: int) -> str:
    return 'nan' if not np.isfinite(value) else f'{value:.{digits}f}'


def read_csv_columns(path: str | pathlib.Path, columns: typing.Sequence[str]) -> np.ndarray:
    """
    Read the named numeric columns of a CSV file with a header, (rows, len(columns)).

    CliError naming the file (and line) for a missing file, missing columns, text, or no rows.
    """
    path = pathlib.Path(path)
    try:
        with path.open(newline='') as fh:
            reader = csv.DictReader(fh)
            missing = [c for c in columns if c not in (reader.fieldnames or [])]
            if missing:
                raise CliError(f"{path}: missing column(s) {', '.join(missing)}; "
                               f"need {','.join(columns)}")
            rows = []
            for row in reader:
                try:
                    rows.append([float(row[c]) for c in columns])
                except (TypeError, ValueError) as err:
                    raise CliError(f'{path}:{reader.line_num}: not a number in '
                                   f"{','.join(columns)}") from err
    except OSError as err:
        raise CliError(f'cannot read {path}: {err.strerror}') from err
    except (csv.Error, UnicodeDecodeError) as err:
        raise CliError(f'{path}: not a readable CSV file ({err})') from err
    if not rows:
        raise CliError(f'{path}: no poses')
    return np.array(rows)
