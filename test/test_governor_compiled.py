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
The governor's compiled step (governor.hpp) held to the Python reference (governor/core.py).

Both run the same closed-form indices (the compiled arithmetic) and the same order of
operations in plain doubles, so over whole sequences they must agree: the same mode and reason
at every step, every number within 1e-12 (a stated tolerance, not bit for bit: no two machines
are promised the same last bit). The sequences go through every mode: following, deviating at
the limits, holding at an assembly-mode change, a caller's hold, a reference given as lengths
only, a measured robot behind the command, non-finite and jumping references, per-pair limits.
"""

from __future__ import annotations

import math
import typing

import numpy as np
from pr_singularity_monitor.governor import (CompiledGovernor, Governor, GovernorConfig,
                                             make_governor, Mode)
from pr_singularity_monitor.kinematics import Robot
from pr_singularity_monitor.monitoring.arithmetic import arithmetic
from pr_singularity_monitor.monitoring.decision import Limits
from pr_singularity_monitor.sim.trajectories import BY_NAME
import pytest

TOL = 1e-12
"""m for the commands, and relative for r and the margins."""
FIELDS = ('deviation_m', 'r_ref', 'r_cmd', 'margin')


@pytest.fixture(scope='module')
def kin(robot: Robot) -> typing.Any:
    return arithmetic('compiled', robot.single.base, robot.single.plat)


def fine(name: str) -> np.ndarray:
    """Return a paper-style trajectory (0.1 s) at 10 ms."""
    poses = BY_NAME[name].poses()
    t = np.arange(0, len(poses) - 1 + 1e-9, 0.1)
    return np.array([np.interp(t, np.arange(len(poses)), poses[:, i]) for i in range(4)]).T


def same(a: typing.Any, b: typing.Any, where: str) -> None:
    assert a.mode == b.mode and a.reason == b.reason and a.ref_safe == b.ref_safe, \
        (where, a, b)
    assert len(a.q) == len(b.q) == 4
    assert max(abs(x - y) for x, y in zip(a.q, b.q)) <= TOL, (where, a.q, b.q)
    for f in FIELDS:
        x, y = getattr(a, f), getattr(b, f)
        assert (math.isnan(x) and math.isnan(y)) or abs(x - y) <= TOL * max(1.0, abs(x)), \
            (where, f, x, y)


def lagged(cmd: typing.Sequence[float], prev: np.ndarray | None) -> np.ndarray:
    """Return where a robot behind its command is: first-order lag, 30 ms at 10 ms ticks."""
    c = np.asarray(cmd, dtype=float)
    return c if prev is None else prev + (c - prev) * (1.0 - math.exp(-0.01 / 0.03))


def run_both(robot: Robot, kin: typing.Any, poses: np.ndarray, config: GovernorConfig,
             script: typing.Callable[[int, tuple, tuple], tuple]) -> dict[str, int]:
    """Step both governors through poses; script(k, q, pose) -> (q_ref, pose_ref, hold)."""
    g = robot.geometry
    py = Governor(kin, config, g.q_min, g.q_max)
    cc = CompiledGovernor(kin, config, g.q_min, g.q_max)
    q = robot.inverse(poses)
    py.start(q[0], poses[0])
    cc.start(q[0], poses[0])
    meas_py = meas_cc = None
    modes: dict[str, int] = {}
    for k, (qk, xk) in enumerate(zip(q, poses)):
        q_ref, pose_ref, hold = script(k, tuple(qk.tolist()), tuple(xk.tolist()))
        a = py.step(q_ref, pose_ref, None if meas_py is None else tuple(meas_py), hold)
        b = cc.step(q_ref, pose_ref, None if meas_cc is None else tuple(meas_cc), hold)
        same(a, b, f'step {k}')
        assert py.mode == cc.mode
        if k % 5:                                  # some steps without a measurement
            meas_py, meas_cc = lagged(a.q, meas_py), lagged(b.q, meas_cc)
        modes[a.mode.name] = modes.get(a.mode.name, 0) + 1
    return modes


@pytest.mark.parametrize('name', ['TT1', 'TT2', 'TT4', 'TT5', 'ACT1', 'VT2'])
def test_the_compiled_step_is_the_python_step(robot: Robot, kin, name: str) -> None:
    modes = run_both(robot, kin, fine(name), GovernorConfig(),
                     lambda k, q, pose: (q, pose if k % 3 else None, ''))
    assert modes.get('DEVIATING', 0) > 0 or modes.get('HOLDING', 0) > 0, modes  # reached a limit


def test_per_pair_limits_holds_nans_and_jumps_alike(robot: Robot, kin) -> None:
    """Pair 14 not judged, a caller's hold, a NaN reference, a jump far past the speed."""
    limits = Limits(omega_limits_deg=(1.8, 1.8, 0.0, 1.8, 1.8, 1.8))
    config = GovernorConfig(limits=limits)
    nan4 = (math.nan,) * 4

    def script(k: int, q: tuple, pose: tuple) -> tuple:
        if 300 <= k < 340:
            return q, pose, 'the monitor holds a stop'
        if k in (500, 501):
            return nan4, None, ''
        if 700 <= k < 720:
            return tuple(v + 0.004 for v in q), None, ''       # 4 mm off, lengths only
        return q, pose, ''

    modes = run_both(robot, kin, fine('TT1'), config, script)
    assert modes.get('HOLDING', 0) >= 40 and modes.get('DEVIATING', 0) > 0, modes


def test_the_choice_of_step_follows_the_core(robot: Robot, kin) -> None:
    g = robot.geometry
    python_kin = arithmetic('python', robot.single.base, robot.single.plat)
    assert isinstance(make_governor(kin, GovernorConfig(), g.q_min, g.q_max), CompiledGovernor)
    assert isinstance(make_governor(python_kin, GovernorConfig(), g.q_min, g.q_max), Governor)


def test_the_compiled_step_refuses_what_the_python_one_refuses(robot: Robot, kin) -> None:
    g = robot.geometry
    cc = CompiledGovernor(kin, GovernorConfig(), g.q_min, g.q_max)
    assert not cc.started and cc.mode == Mode.HOLDING
    with pytest.raises(RuntimeError):
        cc.step(tuple(robot.inverse(fine('TT7')[0])[0].tolist()))
    with pytest.raises(ValueError):
        CompiledGovernor(kin, GovernorConfig(stroke_margin_m=1.0), g.q_min, g.q_max)
