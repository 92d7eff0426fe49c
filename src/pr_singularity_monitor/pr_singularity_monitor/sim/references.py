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
References for the closed-loop simulator: one row per 10 ms tick, lengths and poses.

Four kinds, told apart by the file: the builders' `ref_cart_*` (x z theta psi, m and rad) and
`ref_qinde_*` (q13 q23 q33 q42, m) files, headerless, one row per 10 ms; a bag of ours (its
`/reference/pose` plan, or its `/joint_states` when it has none, resampled to 10 ms); a CSV with
a header `t_s,x_m,z_m,theta_rad,psi_rad` or `t_s,q13_m,q23_m,q33_m,q42_m` and 10 ms rows.
Every error names the file and, where there is one, the row (BadReference; rows are counted
as the file's lines, from 1). No ROS imports.
"""

from __future__ import annotations

import csv
import math
import pathlib
import typing

import numpy as np

from ..importers import pr4dof_refs
from ..kinematics import Robot

TICK_S = 0.01
"""The builders' control period: one reference row per tick."""

MAX_ROW_STEP_M = 0.01
"""Largest actuator change between two rows (1 m/s): a larger one is a jump, not a motion
(their fastest files move 6.2 mm per row)."""

POSE_COLUMNS = ('t_s', 'x_m', 'z_m', 'theta_rad', 'psi_rad')
Q_COLUMNS = ('t_s', 'q13_m', 'q23_m', 'q33_m', 'q42_m')


class BadReference(ValueError):
    """A reference that cannot be simulated: the message names the file and row."""


class Reference(typing.NamedTuple):
    """A reference sampled on the 10 ms tick."""

    name: str              # the file's stem: the output folder's name
    path: str
    q: np.ndarray          # (N, 4) actuator lengths (m)
    poses: np.ndarray      # (N, 4) x, z, theta, psi (m, rad) on one assembly branch
    kind: str              # 'ref_cart', 'ref_qinde', 'bag', 'csv-pose', 'csv-q'

    @property
    def duration_s(self) -> float:
        return (len(self.q) - 1) * TICK_S


def read_reference(path: str | pathlib.Path, robot: Robot,
                   max_row_step_m: float = MAX_ROW_STEP_M) -> Reference:
    """Read one reference of any of the four kinds; BadReference for bad content."""
    path = pathlib.Path(path)
    stem = path.name if path.is_dir() else path.stem
    try:
        if path.is_dir() or path.suffix == '.mcap':
            kind, q, poses = 'bag', *_from_bag(path, robot)
        elif path.suffix.lower() == '.csv':
            kind, q, poses = _from_csv(path, robot)
        elif path.name.startswith('ref_qinde'):
            q = pr4dof_refs.read_rows(path)
            kind, poses = 'ref_qinde', _poses_of(robot, q)
        elif path.name.startswith('ref_cart'):
            poses = pr4dof_refs.read_rows(path)
            kind, q = 'ref_cart', robot.inverse(poses)
        else:
            raise BadReference(f'{path}: not a reference (ref_cart_*, ref_qinde_*, a .csv '
                               'with a header, or a bag)')
    except pr4dof_refs.RefFileError as err:
        raise BadReference(str(err) if str(path) in str(err) else f'{path}: {err}') from err
    _check_rows(path, robot, q, poses, max_row_step_m, 2 if kind.startswith('csv') else 1)
    return Reference(stem, str(path), np.ascontiguousarray(q, dtype=float),
                     np.ascontiguousarray(poses, dtype=float), kind)


def _poses_of(robot: Robot, q: np.ndarray) -> np.ndarray:
    return pr4dof_refs.poses_from_lengths(robot, q).poses


def _check_rows(path: pathlib.Path, robot: Robot, q: np.ndarray, poses: np.ndarray,
                max_step: float, line: int) -> None:
    """Check for finite, reachable rows that do not jump (line: the first row's line)."""
    if len(q) < 2:
        raise BadReference(f'{path}: {len(q)} row(s); a reference needs at least 2')
    bad = ~(np.all(np.isfinite(q), axis=1) & np.all(np.isfinite(poses), axis=1))
    if np.any(bad):
        raise BadReference(f'{path}: row {int(np.argmax(bad)) + line}: not a finite pose')
    g = robot.geometry
    low = (poses[:, 1] < g.z_min) | (np.abs(poses[:, 2]) > g.theta_max) \
        | (np.abs(poses[:, 3]) > g.psi_max)
    if np.any(low):
        k = int(np.argmax(low))
        raise BadReference(f'{path}: row {k + line}: pose {np.round(poses[k], 6).tolist()} is '
                           'outside the workspace bounds of the geometry')
    step = np.max(np.abs(np.diff(q, axis=0)), axis=1)
    if np.any(step > max_step):
        k = int(np.argmax(step > max_step))
        raise BadReference(f'{path}: row {k + 1 + line}: the reference jumps '
                           f'{step[k] * 1000:.3g} mm in one 10 ms row (more than '
                           f'{max_step * 1000:g} mm)')


def _from_csv(path: pathlib.Path, robot: Robot) -> tuple[str, np.ndarray, np.ndarray]:
    try:
        with path.open(newline='') as fh:
            reader = csv.reader(fh)
            header = [h.strip() for h in next(reader, [])]
            if tuple(header) not in (POSE_COLUMNS, Q_COLUMNS):
                raise BadReference(f"{path}: header {','.join(header)!r}; need "
                                   f"{','.join(POSE_COLUMNS)} or {','.join(Q_COLUMNS)}")
            rows = []
            for row in reader:
                if not row or not ''.join(row).strip():
                    continue
                try:
                    rows.append([float(v) for v in row])
                except ValueError as err:
                    raise BadReference(f'{path}: row {reader.line_num}: not a number') from err
                if len(rows[-1]) != 5:
                    raise BadReference(f'{path}: row {reader.line_num}: {len(row)} values, '
                                       'need 5')
    except OSError as err:
        raise BadReference(f'cannot read {path}: {err.strerror}') from err
    except (csv.Error, UnicodeDecodeError) as err:
        raise BadReference(f'{path}: not a readable CSV file ({err})') from err
    if not rows:
        raise BadReference(f'{path}: no rows')
    arr = np.array(rows)
    if not np.all(np.isfinite(arr)):
        k = int(np.argmax(~np.all(np.isfinite(arr), axis=1)))
        raise BadReference(f'{path}: row {k + 2}: non-finite value')
    dt = np.diff(arr[:, 0])
    off = np.abs(dt - TICK_S) > 1e-6
    if np.any(off):
        k = int(np.argmax(off))
        raise BadReference(f'{path}: row {k + 3}: t_s steps {dt[k]:.6g} s; rows must be '
                           f'{TICK_S} s apart')
    if tuple(header) == POSE_COLUMNS:
        poses = arr[:, 1:]
        return 'csv-pose', robot.inverse(poses), poses
    q = arr[:, 1:]
    try:
        return 'csv-q', q, _poses_of(robot, q)
    except pr4dof_refs.RefFileError as err:
        raise BadReference(f'{path}: {err}') from err


def _from_bag(path: pathlib.Path, robot: Robot) -> tuple[np.ndarray, np.ndarray]:
    """Read the bag's plan (/reference/pose), else its encoders, on the 10 ms tick."""
    from ..bagio import BagError, deserialize, read_bag
    from ..kinematics import angles_from_quaternion

    try:
        bag = read_bag(path)
        plan = [m for m in bag.messages if m.topic == '/reference/pose']
        if plan:
            t, rows = [], []
            for m in plan:
                msg = deserialize(m)
                p, o = msg.pose.position, msg.pose.orientation
                theta, psi, _ = angles_from_quaternion(np.array([o.x, o.y, o.z, o.w]))
                t.append(m.timestamp_ns * 1e-9)
                rows.append([p.x, p.z, float(theta), float(psi)])
            poses = _resample(np.array(t), np.array(rows))
            return robot.inverse(poses), poses
        joints = [m for m in bag.messages if m.topic == '/joint_states']
        if not joints:
            raise BadReference(f'{path}: the bag has neither /reference/pose nor '
                               '/joint_states')
        t, rows = [], []
        for m in joints:
            msg = deserialize(m)
            named = dict(zip(msg.name, msg.position))
            rows.append([named.get(n, math.nan) for n in ('q13', 'q23', 'q33', 'q42')])
            t.append(m.timestamp_ns * 1e-9)
        q = _resample(np.array(t), np.array(rows))
        return q, _poses_of(robot, q)
    except BagError as err:
        raise BadReference(str(err)) from err


def _resample(t: np.ndarray, rows: np.ndarray) -> np.ndarray:
    """Linear interpolation of rows (N, 4) at times t onto the 10 ms tick from t[0]."""
    if len(t) < 2 or np.any(np.diff(t) <= 0):
        raise BadReference("the bag's samples are not in increasing time")
    grid = t[0] + np.arange(int(math.floor((t[-1] - t[0]) / TICK_S + 1e-9)) + 1) * TICK_S
    return np.column_stack([np.interp(grid, t, rows[:, i]) for i in range(rows.shape[1])])
