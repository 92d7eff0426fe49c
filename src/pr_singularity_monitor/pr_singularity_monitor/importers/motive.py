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
OptiTrack Motive CSV takes -> PoseStamped messages of one rigid body, streamed row by row.

Layout (OptiTrack's "Data Export: CSV"): row 1 key,value pairs (parsed by key: newer versions add
keys); row 2 empty; rows 3-6 Type, Name, ID and Rotation / Position / error per column (the
first two columns are labels; Motive 3-style exports add a Parent row after ID, so the rows
are found by their labels); then `Frame, Time (Seconds), X, Y, Z, W, X, Y, Z, ...`; then one
row per frame. A rigid body has Rotation X Y Z W, Position X Y Z and maybe an error column; an
untracked frame is empty cells, written as no message (a gap the monitor must see).

Motive's frame is right-handed Y-up; the robot base is Z-up (REP 103). By default
(x, y, z)_robot = (X, -Z, Y)_motive for positions and for the rotation's axes alike (a proper
rotation of +90 deg about X); a --mocap-to-base transform T replaces it: p' = R_T p + t_T and
R' = R_T R R_T^T (the rigid body's local axes are Motive's at its creation, Motive's default).
"""

from __future__ import annotations

import csv
import datetime
import math
import pathlib
import re
import typing

import numpy as np

from .common import ImportInputError, Progress, Summary
from ..bagio import pose_message, POSE_TOPIC, POSE_TYPE
from ..kinematics import matrix_from_quaternion

BASE_FRAME = 'base_link'
UNITS = {'meters': 1.0, 'm': 1.0, 'centimeters': 0.01, 'cm': 0.01, 'millimeters': 0.001,
         'mm': 0.001}
Y_UP_TO_Z_UP = (0.0, 0.0, 0.0, math.sqrt(0.5), 0.0, 0.0, math.sqrt(0.5))
"""x y z qx qy qz qw: +90 deg about X maps (X, Y, Z) to (X, -Z, Y)."""


class Take(typing.NamedTuple):
    meta: dict[str, str]
    start_ns: int
    scale: float                  # length unit -> m
    columns: dict[str, int]       # rx ry rz rw px py pz -> column index
    width: int                    # cells per row
    data_line: int                # line number of the first frame row


_AM_PM = re.compile(r'\s*([ap])\.?\s*m\.?\s*$', re.IGNORECASE)
"""The 12 h suffix as Windows locales write it: `PM`, `P.M.`, `p. m.` (Spanish), ..."""


def parse_start_time(text: str) -> int:
    """
    Parse Capture Start Time into ns since the epoch, taken as UTC.

    E.g. `2016-01-05 03.49.50.755 PM` (12 h, also `P.M.` or `p. m.`) or without AM/PM (24 h),
    taken as UTC (a take does not say its time zone), in ns since the epoch.
    """
    text = text.strip()
    suffix = _AM_PM.search(text)
    if suffix:
        text = f'{text[:suffix.start()]} {suffix.group(1).upper()}M'
    for fmt in ('%Y-%m-%d %I.%M.%S.%f %p', '%Y-%m-%d %H.%M.%S.%f', '%Y-%m-%d %I.%M.%S %p',
                '%Y-%m-%d %H.%M.%S'):
        try:
            stamp = datetime.datetime.strptime(text, fmt)
        except ValueError:
            continue
        stamp = stamp.replace(tzinfo=datetime.timezone.utc)
        return int(stamp.timestamp()) * 1_000_000_000 + stamp.microsecond * 1000
    raise ImportInputError(f'Capture Start Time {text!r} is not like '
                           "'2016-01-05 03.49.50.755 PM'")


def read_header(rows: typing.Iterator[list[str]], path: pathlib.Path, rigid_body: str) -> Take:
    """Read the metadata and the rigid body's columns; ImportInputError with the reason."""
    try:
        first = next(rows)
    except StopIteration:
        raise ImportInputError(f'{path}: empty file') from None
    meta = {first[k].strip(): first[k + 1].strip() for k in range(0, len(first) - 1, 2)}
    if 'Format Version' not in meta:
        raise ImportInputError(f"{path}:1: not a Motive CSV export (no 'Format Version' key)")
    rotation = meta.get('Rotation Type', '')
    if rotation.lower() != 'quaternion':
        raise ImportInputError(f"{path}: Rotation Type is {rotation or 'missing'!r}; export the "
                               'take with Rotation Type Quaternion')
    units = meta.get('Length Units', '')
    if units.lower() not in UNITS:
        raise ImportInputError(f'{path}: unknown Length Units {units!r} (Meters, Centimeters '
                               'or Millimeters)')
    if 'Capture Start Time' not in meta:
        raise ImportInputError(f'{path}: no Capture Start Time in the first row')
    start_ns = parse_start_time(meta['Capture Start Time'])
    header: list[list[str]] = []
    line = 1
    for row in rows:
        line += 1
        if row and row[0].strip() == 'Frame':
            break
        header.append(row)
    else:
        raise ImportInputError(f"{path}: no 'Frame, Time (Seconds), ...' header row")
    # Rows found by the label in their second cell (a `Parent` row may follow `ID`);
    # the row right above the Frame row says Rotation / Position / error per column.
    labelled = {r[1].strip(): r for r in header if len(r) > 1 and r[1].strip()}
    kind_row = header[-1] if header else []
    if ('Type' not in labelled or 'Name' not in labelled
            or (len(kind_row) > 1 and kind_row[1].strip() in labelled)):
        raise ImportInputError(f'{path}:{line}: expected Type and Name rows and a Rotation / '
                               'Position row above the Frame row')
    types, names, kinds = (r + [''] * (len(row) - len(r))
                           for r in (labelled['Type'], labelled['Name'], kind_row))
    axes = row
    columns: dict[str, int] = {}
    present = sorted({names[k].strip() for k in range(2, len(row))
                      if types[k].strip() == 'Rigid Body' and names[k].strip()})
    for k in range(2, len(row)):
        if types[k].strip() != 'Rigid Body' or names[k].strip() != rigid_body:
            continue
        kind, axis = kinds[k].strip().lower(), axes[k].strip().lower()
        if kind == 'rotation' and axis in ('x', 'y', 'z', 'w'):
            columns.setdefault('r' + axis, k)
        elif kind == 'position' and axis in ('x', 'y', 'z'):
            columns.setdefault('p' + axis, k)
    if not columns:
        raise ImportInputError(f'{path}: no rigid body {rigid_body!r}; the take has '
                               f"{', '.join(present) or 'no rigid bodies'}")
    missing = [c for c in ('rx', 'ry', 'rz', 'rw', 'px', 'py', 'pz') if c not in columns]
    if missing:
        raise ImportInputError(f'{path}: rigid body {rigid_body!r} lacks column(s) '
                               f"{', '.join(missing)}")
    return Take(meta, start_ns, UNITS[units.lower()], columns, len(row), line + 1)


def _cells(text: str) -> list[str]:
    """One CSV line's cells."""
    return next(csv.reader([text]))


def frames(path: pathlib.Path, rigid_body: str, mocap_to_base: typing.Sequence[float],
           summary: Summary) -> tuple[Take, typing.Iterator[tuple[int, str, str, typing.Any]]]:
    """
    Return the take's header (checked now) and a generator of its messages.

    The messages are (t_ns, topic, type, PoseStamped).
    """
    fh = open(path, newline='', encoding='utf-8-sig')
    try:             # one pass over the file: the header rows, then the frames where it stopped
        take = read_header((_cells(text) for text in fh), path, rigid_body)
    except (csv.Error, UnicodeDecodeError) as err:
        fh.close()
        raise ImportInputError(f'{path}: {err}') from err
    except ImportInputError:
        fh.close()
        raise
    t = np.asarray(mocap_to_base, dtype=float)
    r_t = matrix_from_quaternion(t[3:7] / np.linalg.norm(t[3:7]))
    shift = t[:3]

    def generate() -> typing.Iterator[tuple[int, str, str, typing.Any]]:
        with fh:
            progress = Progress(path.stat().st_size, f'import-motive {path.name}')
            line = take.data_line - 1
            done = 0
            for text in fh:
                line += 1
                done += len(text)
                progress.update(done)
                if text.strip():
                    yield from _frame(_cells(text), line)
            progress.close()

    c = take.columns

    def _frame(row: list[str], line: int) -> typing.Iterator[tuple[int, str, str, typing.Any]]:
        if len(row) != take.width:
            raise ImportInputError(f'{path}:{line}: {len(row)} cells, the header has '
                                   f'{take.width}')
        cells = [row[c[k]].strip() for k in ('rx', 'ry', 'rz', 'rw', 'px', 'py', 'pz')]
        if any(cell == '' for cell in cells):
            summary.gaps += 1                     # untracked: no message, a gap
            return
        try:
            rx, ry, rz, rw, px, py, pz = (float(v) for v in cells)
            t_s = float(row[1])
        except ValueError:
            raise ImportInputError(f'{path}:{line}: a non-numeric cell') from None
        quat = np.array([rx, ry, rz, rw])
        norm = np.linalg.norm(quat)
        if not (math.isfinite(t_s) and norm > 0 and all(map(math.isfinite, (px, py, pz)))):
            raise ImportInputError(f'{path}:{line}: a non-finite value')
        position = r_t @ (np.array([px, py, pz]) * take.scale) + shift
        # R' = R_T R R_T^T: the quaternion's axis turns with R_T, its angle (w) stays
        axis = r_t @ (quat[:3] / norm)
        t_ns = take.start_ns + int(round(t_s * 1e9))
        summary.count(POSE_TOPIC)
        yield (t_ns, POSE_TOPIC, POSE_TYPE,
               pose_message(t_ns, BASE_FRAME, position, (*axis, rw / norm)))

    return take, generate()
