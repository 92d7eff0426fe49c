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
Actuator strokes as their own input: where they come from, and the samples past them.

The strokes (q_min, q_max per actuator q13 q23 q33 q42, m) come from a geometry file, from the
builders' q_lim (their software limits, which references run on the real robot exceed), or
from the command line; every tool that uses them says which. A planned sample past them is
reported (sample numbers and distance in mm), not refused. Pure numpy, no ROS.
"""

from __future__ import annotations

import pathlib
import typing

import numpy as np
import yaml

from ..kinematics.robot import ACTUATORS

DEFAULT_SOURCE = "this project's default 0.45-1.10 m, a Table 1 convention (docs/kinematics.md)"
TABLE1_SOURCE = 'the shipped Table 1 geometry, a project convention (docs/kinematics.md)'


class Strokes(typing.NamedTuple):
    """The strokes in force and where they come from."""

    q_min: tuple[float, ...]
    q_max: tuple[float, ...]
    source: str

    def text(self) -> str:
        """One line: the values and their source."""
        lo = ', '.join(f'{v:g}' for v in self.q_min)
        hi = ', '.join(f'{v:g}' for v in self.q_max)
        return f'strokes q_min [{lo}] q_max [{hi}] m ({self.source})'

    def as_dict(self) -> dict[str, typing.Any]:
        """JSON-ready."""
        return {'q_min': list(self.q_min), 'q_max': list(self.q_max), 'source': self.source}


def file_source(path: str | pathlib.Path) -> str:
    """Where a geometry file's strokes come from: its strokes_source, itself, or the default."""
    path = pathlib.Path(path)
    try:
        data = yaml.safe_load(path.read_text())
        limits = data.get('limits') or {}
    except (OSError, yaml.YAMLError, AttributeError):
        return str(path)
    if not isinstance(limits, dict) or 'q_min' not in limits or 'q_max' not in limits:
        return f'{path.name} has none: {DEFAULT_SOURCE}'
    recorded = limits.get('strokes_source')
    return f'{path.name}: {recorded}' if recorded else path.name


def past_strokes(q: np.ndarray, q_min: typing.Sequence[float],
                 q_max: typing.Sequence[float]) -> dict[str, typing.Any]:
    """
    Report the samples (0-based rows) whose lengths q (N, 4) are past the strokes.

    Keys: samples (count), first_sample, max_mm, and runs: one per actuator, side and run of
    consecutive samples, with first_sample, last_sample, samples, limit_m and max_mm.
    """
    q = np.asarray(q, dtype=float)
    below = np.maximum(np.asarray(q_min)[None, :] - q, 0.0)
    above = np.maximum(q - np.asarray(q_max)[None, :], 0.0)
    past = np.any((below > 0) | (above > 0), axis=1)
    runs = []
    for a, name in enumerate(ACTUATORS):
        for side, dist, limit in (('below q_min', below[:, a], q_min[a]),
                                  ('above q_max', above[:, a], q_max[a])):
            for first, last in _runs(dist > 0):
                runs.append({'actuator': name, 'side': side, 'limit_m': float(limit),
                             'first_sample': first, 'last_sample': last,
                             'samples': last - first + 1,
                             'max_mm': float(1000 * np.max(dist[first:last + 1]))})
    runs.sort(key=lambda r: (r['first_sample'], r['actuator']))
    hits = np.nonzero(past)[0]
    return {'samples': int(past.sum()),
            'first_sample': int(hits[0]) if len(hits) else None,
            'max_mm': float(1000 * max(np.max(below, initial=0.0), np.max(above, initial=0.0))),
            'runs': runs}


def _runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """(first, last) index of every run of True."""
    edges = np.diff(np.concatenate([[0], mask.astype(np.int8), [0]]))
    return list(zip(np.nonzero(edges == 1)[0].tolist(), (np.nonzero(edges == -1)[0] - 1).tolist()))


def describe(report: dict[str, typing.Any], limit: int = 10) -> list[str]:
    """Text lines for a past_strokes report (the first `limit` runs)."""
    if not report['samples']:
        return ['every sample within the strokes']
    lines = [f"{report['samples']} samples past the strokes (first {report['first_sample']}, "
             f"up to {report['max_mm']:.2f} mm); the robot cannot follow them there unless its "
             'real strokes are longer:']
    for r in report['runs'][:limit]:
        where = (f"sample {r['first_sample']}" if r['samples'] == 1 else
                 f"samples {r['first_sample']}-{r['last_sample']} ({r['samples']})")
        lines.append(f"  {r['actuator']} {r['side']} {r['limit_m']:g} m at {where}, by up to "
                     f"{r['max_mm']:.2f} mm")
    if len(report['runs']) > limit:
        lines.append(f"  ... and {len(report['runs']) - limit} more runs (--json lists all)")
    return lines
