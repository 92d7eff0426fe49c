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
What both importers share: their error, the summary, a progress bar, a bag written whole.

The progress bar is a terminal one; the bag is written whole or not at all. No ROS imports.
"""

from __future__ import annotations

import contextlib
import pathlib
import shutil
import sys
import tempfile
import time
import typing

from ..bagio import BagError, write_bag


class ImportInputError(Exception):
    """An input the importer refuses (one line for the user, exit code 2, no bag left)."""


class Summary:
    """Counts for the closing summary: messages per topic, gaps, dropped lines, warnings."""

    def __init__(self) -> None:
        self.messages: dict[str, int] = {}
        self.gaps = 0                    # untracked frames (Motive) written as no message
        self.dropped_lines = 0
        self.warnings: list[str] = []

    def count(self, topic: str) -> None:
        self.messages[topic] = self.messages.get(topic, 0) + 1

    def warn(self, text: str) -> None:
        self.warnings.append(text)
        print(f'warning: {text}', file=sys.stderr)

    def text(self, out: pathlib.Path) -> str:
        lines = [f'wrote {out}']
        lines += [f'  {topic}: {n} messages' for topic, n in sorted(self.messages.items())]
        lines.append(f'  gaps (untracked frames, no message): {self.gaps}')
        lines.append(f'  dropped lines: {self.dropped_lines}')
        if self.warnings:
            lines.append(f'  warnings: {len(self.warnings)}')
        return '\n'.join(lines)


class Progress:
    """A one-line progress bar on stderr, only when stderr is a terminal; at most 10 Hz."""

    def __init__(self, total_bytes: int, label: str, stream: typing.TextIO = sys.stderr) -> None:
        self.total = max(total_bytes, 1)
        self.label = label
        self.stream = stream
        self.enabled = stream.isatty()
        self._shown = 0.0

    def update(self, done_bytes: int) -> None:
        now = time.monotonic()
        if not self.enabled or now - self._shown < 0.1:
            return
        self._shown = now
        frac = min(done_bytes / self.total, 1.0)
        bar = '#' * int(frac * 30)
        self.stream.write(f'\r{self.label} [{bar:<30}] {frac * 100:5.1f}%')
        self.stream.flush()

    def close(self) -> None:
        if self.enabled:
            self.stream.write(f"\r{self.label} [{'#' * 30}] 100.0%\n")
            self.stream.flush()


def check_out(out: pathlib.Path) -> None:
    if out.exists():
        raise ImportInputError(f'{out} exists already; choose a new --out')


def write_whole(out: pathlib.Path, messages: typing.Iterable[tuple[int, str, str, typing.Any]],
                custom_data: dict[str, str]) -> None:
    """
    Write the bag into a hidden folder beside `out` and move it into place at the end.

    So an error midway (a bad row, Ctrl-C) leaves no bag behind.
    """
    check_out(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    scratch = pathlib.Path(tempfile.mkdtemp(prefix=f'.{out.name}.', dir=out.parent))
    try:
        write_bag(scratch / out.name, messages, custom_data)
        (scratch / out.name).rename(out)
    except BagError as err:
        raise ImportInputError(str(err)) from err
    finally:
        with contextlib.suppress(OSError):
            shutil.rmtree(scratch)
