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
The builders' planned references: ref_cart_* and ref_qinde_* files.

ref_cart_*: x z theta psi (m and rad); ref_qinde_*: actuator lengths q13 q23 q33 q42 (m).
Headerless, whitespace-separated, one row per control period, CRLF line ends as their
generators write them. No ROS imports.
"""

from __future__ import annotations

import math
import pathlib
import typing

import numpy as np

from ..kinematics import Robot


class RefFileError(ValueError):
    """A reference file that cannot be read as four numbers per row."""


def read_rows(path: str | pathlib.Path, columns: int = 4) -> np.ndarray:
    """Read the rows (N, columns) of a headerless whitespace-separated file, blanks skipped."""
    path = pathlib.Path(path)
    try:
        text = path.read_text(errors='strict')
    except OSError as err:
        raise RefFileError(f'cannot read {path}: {err.strerror}') from err
    except UnicodeDecodeError as err:
        raise RefFileError(f'{path}: not a text file ({err.reason})') from err
    rows = []
    for number, line in enumerate(text.splitlines(), start=1):
        fields = line.split()
        if not fields:
            continue
        if len(fields) != columns:
            raise RefFileError(f'{path}:{number}: {len(fields)} values, need {columns}')
        try:
            values = [float(v) for v in fields]
        except ValueError as err:
            raise RefFileError(f'{path}:{number}: not a number ({err})') from err
        if not all(math.isfinite(v) for v in values):
            raise RefFileError(f'{path}:{number}: non-finite value')
        rows.append(values)
    if not rows:
        raise RefFileError(f'{path}: no rows')
    return np.array(rows)


class JointPath(typing.NamedTuple):
    """Poses from actuator lengths by forward kinematics along one assembly branch."""

    poses: np.ndarray          # (N, 4)
    start_solutions: int       # feasible real solutions at row 0 (the choice among them)
    residual_max_m: float      # max |q(pose) - q| along the path


def poses_from_lengths(robot: Robot, q: np.ndarray,
                       near: typing.Sequence[float] | None = None) -> JointPath:
    """
    Get the poses of each row by forward kinematics along one assembly branch.

    Row 0: the feasible solution nearest to `near` (default: the one with the smallest
    |theta| + |psi|); then Newton from the previous pose so that the path stays on that branch.
    RefFileError when row 0 has no feasible solution or the branch is lost (a singularity on
    the way).
    """
    pose, solutions = _start_pose(robot, q[0], near)
    out = np.empty((len(q), 4))
    worst = 0.0
    for k, qk in enumerate(q):
        pose = robot.track(pose, qk, iterations=12)
        residual = float(np.max(np.abs(robot.inverse(pose)[0] - qk)))
        if not residual <= 1e-9:
            raise RefFileError(f'row {k + 1}: forward kinematics lost the branch (leg lengths '
                               f'missed by {residual * 1000:.3g} mm)')
        worst = max(worst, residual)
        out[k] = pose
    return JointPath(out, solutions, worst)


def _start_pose(robot: Robot, q0: np.ndarray,
                near: typing.Sequence[float] | None) -> tuple[np.ndarray, int]:
    """Row 0's pose (the complete forward kinematics' choice) and its feasible solutions."""
    first = robot.forward(q0, check_strokes=False)      # past the strokes: reported, not lost
    ok = first.feasible & (first.poses[:, 1] > 0) if len(first.poses) else np.zeros(0, bool)
    if not np.any(ok):
        raise RefFileError(f'row 1: no feasible forward-kinematics solution for q {list(q0)} '
                           f'({first.reason or "outside the workspace bounds"})')
    candidates = first.poses[ok]
    if near is not None:
        score = np.max(np.abs(candidates - np.asarray(near, dtype=float)), axis=1)
    else:
        score = np.abs(candidates[:, 2]) + np.abs(candidates[:, 3])
    return candidates[int(np.argmin(score))], int(ok.sum())
