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

"""Contenders side by side: a markdown table over seeds and plots of the binding index."""

from __future__ import annotations

import csv
import math
import pathlib
import typing

import numpy as np

COLUMNS = (  # (summary key, header, how seeds combine: the worst is max or min)
    ('stops', 'stops', max),
    ('samples_below_limit', 'phys. below', max),
    ('loss_of_control', 'loss', max),
    ('completed', 'completed', min),
    ('completion_s', 'completion s', max),
    ('dev_q_max_mm', 'dev q max mm', max),
    ('dev_q_rms_mm', 'dev q rms mm', max),
    ('min_abs_det_jd', 'min |det|', min),
    ('min_omega_deg', 'min Omega deg', min),
    ('step_us_p99', 'step p99 us', max),
)


def _number(v: typing.Any) -> float:
    if isinstance(v, bool):
        return float(v)
    return math.nan if v is None else float(v)


def _cell(values: list[float], worst: typing.Callable, key: str) -> str:
    if key in ('loss_of_control', 'completed'):
        return f'{int(sum(values))}/{len(values)}'
    finite = [v for v in values if math.isfinite(v)]
    if not finite:
        return '-'
    mean = sum(finite) / len(finite)
    digits = 4 if key == 'min_abs_det_jd' else 2
    return f'{mean:.{digits}f} ({worst(finite):.{digits}f})' if len(values) > 1 \
        else f'{mean:.{digits}f}'


def table(runs: list[dict[str, typing.Any]]) -> str:
    """Markdown: one row per reference and contender, mean (worst) over seeds."""
    lines = ['SYNTHETIC: closed-loop simulation (docs/simulation.md). Cells: mean over seeds '
             '(worst); loss and completed: runs out of seeds.', '',
             '| reference | contender | seeds | ' + ' | '.join(h for _, h, _ in COLUMNS) + ' |',
             '|' + '---|' * (3 + len(COLUMNS))]
    groups: dict[tuple[str, str], list] = {}
    for r in runs:
        groups.setdefault((pathlib.Path(r['reference']).name, r['contender']), []).append(r)
    for (ref, name), group in groups.items():
        cells = [_cell([_number(r[key]) for r in group], worst, key)
                 for key, _, worst in COLUMNS]
        lines.append(f'| {ref} | {name} | {len(group)} | ' + ' | '.join(cells) + ' |')
    return '\n'.join(lines)


def _series(path: pathlib.Path, limits: typing.Any) -> tuple[np.ndarray, np.ndarray,
                                                             np.ndarray]:
    """t, r (the binding index at the physical pose) and the deviation (mm) of one CSV."""
    from ..contenders.base import ratio

    class _Ind(typing.NamedTuple):
        det_jd: float
        omega_deg: tuple

    t, r, dev = [], [], []
    with path.open() as fh:
        for row in csv.DictReader(fh):
            t.append(float(row['t_s']))
            omega = tuple(float(row[k]) for k in row if k.startswith('omega_'))
            r.append(ratio(_Ind(float(row['det_jd']), omega), limits))
            dev.append(1000 * max(abs(float(row[f'{a}_cmd']) - float(row[f'{a}_ref']))
                                  for a in ('q13', 'q23', 'q33', 'q42')))
    return np.array(t), np.array(r), np.array(dev)


def plots(out: pathlib.Path, refs: list, stems: list[str], names: list[str],
          runs: list[dict[str, typing.Any]], limits: typing.Any = None) -> list[pathlib.Path]:
    """One PNG per reference: r over time per contender (seed 0) and the deviation."""
    import matplotlib

    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    from ..monitoring.decision import Limits

    limits = limits or Limits()
    written = []
    for stem in stems:
        fig, (ax_r, ax_d) = plt.subplots(2, 1, figsize=(9, 6), sharex=True)
        for name in names:
            path = out / stem / name / 'seed0.csv'
            if not path.exists():
                continue
            t, r, dev = _series(path, limits)
            ax_r.plot(t, r, label=name, linewidth=1)
            ax_d.plot(t, dev, label=name, linewidth=1)
        ax_r.axhline(1.0, color='k', linestyle='--', linewidth=0.8)
        ax_r.set_ylabel('r at the physical pose (1 = limit)')
        ax_r.set_ylim(0, 4)
        ax_r.legend(loc='upper right', fontsize=8)
        ax_r.set_title(f'{stem}: SYNTHETIC closed-loop simulation, seed 0')
        ax_d.set_ylabel('max |q_cmd - q_ref| (mm)')
        ax_d.set_xlabel('t (s)')
        fig.tight_layout()
        path = out / f'{stem}.png'
        fig.savefig(path, dpi=90)
        plt.close(fig)
        written.append(path)
    return written
