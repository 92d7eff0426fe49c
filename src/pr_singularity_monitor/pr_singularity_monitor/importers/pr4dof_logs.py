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
The builders' controller logs -> bag messages, streamed row by row.

One plain-text file per signal, whitespace-separated, one row per control period (10 ms), no
time column, CRLF line endings (LF accepted too); a file cut while it was written ends in a
line without a line ending, which is dropped with a warning. Row k is stamped start + k * period.
The measured poses (`med_cart_*`) are the controller's forward kinematics of its encoders, not
motion capture: the bag's metadata says so.
"""

from __future__ import annotations

import math
import os
import pathlib
import typing

import numpy as np

from .common import ImportInputError, Progress, Summary
from ..bagio import (CONTROLLER_OTS_TOPIC, JOINT_NAMES, joint_state_message, JOINT_STATE_TYPE,
                     JOINT_STATES_TOPIC, pose_message, POSE_TOPIC, POSE_TYPE, PROTS_TYPE,
                     REFERENCE_TOPIC, TYPESTORE)
from ..kinematics import quaternion_from_angles

BASE_FRAME = 'base_link'
POSE_NOTE = ("the poses on /mocap/platform/pose are the controller's measured poses, computed by "
             'forward kinematics of its encoders (not motion capture)')


class LogFile:
    """Rows of one log file as floats, with the rules of the module docstring."""

    def __init__(self, path: pathlib.Path, columns: int, summary: Summary) -> None:
        self.path, self.columns, self.summary = path, columns, summary
        if not path.is_file():
            raise ImportInputError(f'{path}: no such file')
        self.rows_read = 0

    def rows(self, progress: typing.Callable[[int], None] = lambda n: None
             ) -> typing.Iterator[list[float]]:
        with open(self.path, newline='', encoding='ascii', errors='replace') as fh:
            line_no, previous = 0, None
            for text in fh:
                if previous is not None:
                    yield from self._row(previous, line_no, last=False)
                line_no += 1
                progress(len(text))
                previous = text
            if previous is not None:
                yield from self._row(previous, line_no, last=True)

    def _row(self, text: str, line_no: int, last: bool) -> typing.Iterator[list[float]]:
        if last and not text.endswith('\n'):
            self.summary.dropped_lines += 1
            self.summary.warn(f'{self.path}:{line_no}: last line has no line ending (a truncated '
                              'file): dropped')
            return
        cells = text.split()
        if not cells:
            return
        if len(cells) != self.columns:
            raise ImportInputError(f'{self.path}:{line_no}: {len(cells)} columns, expected '
                                   f'{self.columns}')
        try:
            values = [float(c) for c in cells]
        except ValueError:
            raise ImportInputError(f'{self.path}:{line_no}: a non-numeric cell') from None
        if not all(map(math.isfinite, values)):
            raise ImportInputError(f'{self.path}:{line_no}: a non-finite value')
        self.rows_read += 1
        yield values


def count_rows(path: pathlib.Path) -> int:
    with open(path, 'rb') as fh:
        return sum(1 for line in fh if line.strip())


def default_start_ns(pose: pathlib.Path, period_s: float) -> int:
    """
    Return the start time without --start-time, from the pose file.

    The pose file was last written at its last row, so its modification time minus the rows'
    duration.
    """
    return int(os.stat(pose).st_mtime_ns - max(count_rows(pose) - 1, 0) * period_s * 1e9)


def _pose(t_ns: int, row: list[float]) -> typing.Any:
    x, z, theta, psi = row
    return pose_message(t_ns, BASE_FRAME, (x, 0.0, z), quaternion_from_angles(theta, psi))


def _ots(t_ns: int, row: list[float]) -> typing.Any:
    types = TYPESTORE.types
    stamp = types['builtin_interfaces/msg/Time'](sec=t_ns // 1_000_000_000,
                                                 nanosec=t_ns % 1_000_000_000)
    return types[PROTS_TYPE](
        header=types['std_msgs/msg/Header'](stamp=stamp, frame_id=''),
        init_time=stamp, current_time=stamp, ots_ang=np.asarray(row, dtype=np.float64),
        ots=types['pr_msgs/msg/PRMat'](rows=0, cols=0, data=np.zeros(0)))


SIGNALS = {    # option: (columns, topic, msgtype, message builder)
    'pose': (4, POSE_TOPIC, POSE_TYPE, _pose),
    'joints': (4, JOINT_STATES_TOPIC, JOINT_STATE_TYPE,
               lambda t, row: joint_state_message(t, JOINT_NAMES, row)),
    'reference': (4, REFERENCE_TOPIC, POSE_TYPE, _pose),
    'ots': (6, CONTROLLER_OTS_TOPIC, PROTS_TYPE, _ots),
}


def messages(files: dict[str, pathlib.Path], start_ns: int, period_s: float,
             summary: Summary) -> typing.Iterator[tuple[int, str, str, typing.Any]]:
    """
    Yield (t_ns, topic, type, message) for row k of every file at start + k * period.

    In time order; files of different lengths each keep their rows (with a warning).
    """
    logs = {name: LogFile(path, SIGNALS[name][0], summary) for name, path in files.items()}
    total = sum(p.stat().st_size for p in files.values())
    progress = Progress(total, 'import-pr4dof')
    done = [0]

    def advance(n: int) -> None:
        done[0] += n
        progress.update(done[0])

    iters = {name: log.rows(advance) for name, log in logs.items()}
    k = 0
    while iters:
        t_ns = start_ns + int(round(k * period_s * 1e9))
        for name in list(iters):
            row = next(iters[name], None)
            if row is None:
                del iters[name]
                continue
            _, topic, msgtype, build = SIGNALS[name]
            summary.count(topic)
            yield t_ns, topic, msgtype, build(t_ns, row)
        k += 1
    progress.close()
    lengths = {name: log.rows_read for name, log in logs.items()}
    if len(set(lengths.values())) > 1:
        summary.warn('the files have different lengths (rows: '
                     + ', '.join(f'{files[n].name} {c}' for n, c in lengths.items())
                     + '); each keeps its own rows')
