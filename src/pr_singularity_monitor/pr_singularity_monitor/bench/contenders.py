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
Per-step cost of the contenders and the speed of the closed-loop simulator (issues 29, 30).

Each contender runs one SYNTHETIC 60 s singular session (sim/singular_refs.py on the Table 1
build: out below the limits and back) in the closed-loop simulator; its own step is timed
there (Session.step_ns: the thread's CPU time around contender.step only, so that another
process's load is not counted as the step's cost), with the per-pose
arithmetic in plain Python and in the compiled core. The session's wall time is the
simulator's speed. Reported, never asserted: the targets are stated beside the numbers.
"""

from __future__ import annotations

import time
import typing

import numpy as np

from ..contenders import FACTORIES
from ..kinematics import Robot
from ..monitoring.decision import Limits
from ..sim.references import Reference, TICK_S
from ..sim.session import Session, SessionConfig
from ..sim.singular_refs import singular_reference

SESSION_S = 60.0
TARGETS = {'governor.python_p99_us': 1000.0, 'governor.compiled_p99_us': 50.0,
           'simulate_60s_wall_s': 10.0}


def session_reference(robot: Robot, limits: Limits) -> Reference:
    """Make the synthetic singular reference, held at its start to last SESSION_S."""
    poses = singular_reference(robot, limits)
    n = int(round(SESSION_S / TICK_S)) + 1
    if len(poses) < n:
        poses = np.vstack([np.repeat(poses[:1], n - len(poses), axis=0), poses])
    return Reference('synthetic-singular-60s', '(synthetic)', robot.inverse(poses), poses,
                     'csv-pose')


def bench_contenders(robot: Robot, quick: bool,
                     names: typing.Sequence[str] = ('governor', 'evader', 'scaling', 'none')
                     ) -> dict[str, typing.Any]:
    """Per-step p50 / p99 / max (us) per contender and core, and the 60 s session's wall time."""
    limits = Limits()
    ref = session_reference(robot, limits)
    if quick:
        ref = ref._replace(q=ref.q[::4].copy(), poses=ref.poses[::4].copy())
    out: dict[str, typing.Any] = {'reference': f'{ref.name} ({len(ref.q)} rows)',
                                  'targets': TARGETS}
    for core in ('python', 'compiled'):
        for name in names:
            session = Session(robot, ref, FACTORIES[name], limits, SessionConfig(core=core), 0)
            start = time.perf_counter()
            rows = session.run()
            wall = time.perf_counter() - start
            steps = np.array(session.step_ns, dtype=float) / 1000.0
            modified = np.array([r.mode not in ('following', 'halted') for r in rows])
            near = steps[modified[:len(steps)]] if len(steps) else steps
            s = session.summary(rows)
            out[f'{name}.{core}'] = {
                'p50_us': float(np.percentile(steps, 50)),
                'p99_us': float(np.percentile(steps, 99)),
                'max_us': float(np.max(steps)),
                'p99_modified_us': float(np.percentile(near, 99)) if len(near) else None,
                'steps': int(len(steps)), 'modified_steps': int(np.sum(modified)),
                'session_wall_s': wall, 'simulated_s': len(rows) * TICK_S,
                'stops': s['stops'], 'completed': s['completed']}
    out['simulate_60s_wall_s'] = out['none.compiled']['session_wall_s']
    return out


def describe(result: dict[str, typing.Any]) -> list[str]:
    """Text lines, each target beside its number (met / NOT met)."""
    lines = [f"contenders on {result['reference']}: per-step us (p50 / p99 / max)"]
    for key, value in result.items():
        if isinstance(value, dict) and 'p99_us' in value:
            lines.append(f"  {key:20s} {value['p50_us']:8.1f} {value['p99_us']:8.1f} "
                         f"{value['max_us']:9.1f}  session {value['session_wall_s']:.1f} s for "
                         f"{value['simulated_s']:.0f} s simulated")
    checks = (('governor.python', 'p99_us', 'governor.python_p99_us'),
              ('governor.compiled', 'p99_us', 'governor.compiled_p99_us'))
    for key, field, target in checks:
        if key in result:
            got, want = result[key][field], TARGETS[target]
            verdict = 'met' if got <= want else 'NOT met'
            lines.append(f'  {key} p99 {got:.1f} us, target <= {want:g} us: {verdict}')
    wall = result['simulate_60s_wall_s']
    verdict = 'met' if wall <= TARGETS['simulate_60s_wall_s'] else 'NOT met'
    lines.append(f'  one 60 s session (none, compiled core): {wall:.1f} s, target <= '
                 f"{TARGETS['simulate_60s_wall_s']:g} s: {verdict}")
    return lines
