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
The governor over hostile sequences (issue 30): jumps, glitches, dither, odd poses.

Each case is a sequence a real reference or encoder can produce, found by an independent
attack on the governor. Oracles: the exact closed-form indices along each step (sampled far
finer than the governor's own checks), the configured bounds, and a run fed clean input.
"""

from __future__ import annotations

import math
import typing

import numpy as np
from pr_singularity_monitor.governor import Governor, GovernorConfig, Mode
from pr_singularity_monitor.governor.compiled import make_governor
from pr_singularity_monitor.kinematics import Robot
from pr_singularity_monitor.monitoring.arithmetic import arithmetic
from pr_singularity_monitor.monitoring.decision import Limits
from pr_singularity_monitor.sim.trajectories import BY_NAME
import pytest

CFG = GovernorConfig()
VMAX = CFG.max_speed_m_s * CFG.period_s                     # the most a command moves per step


def build(robot: Robot, kind: str, cfg: GovernorConfig = CFG) -> typing.Any:
    """Make the Python step (kind 'python') or the compiled one, on the compiled arithmetic."""
    g = robot.geometry
    kin = arithmetic('compiled', robot.single.base, robot.single.plat)
    if kind == 'python':
        return Governor(kin, cfg, g.q_min, g.q_max)
    return make_governor(kin, cfg, g.q_min, g.q_max)


@pytest.fixture(params=['python', 'compiled'])
def gov(robot: Robot, request: pytest.FixtureRequest) -> typing.Any:
    return build(robot, request.param)


def fine(name: str) -> np.ndarray:
    poses = BY_NAME[name].poses()
    t = np.arange(0, len(poses) - 1 + 1e-9, 0.1)
    return np.array([np.interp(t, np.arange(len(poses)), poses[:, i]) for i in range(4)]).T


def r_min(robot: Robot, pose: np.ndarray) -> tuple[float, float]:
    """Return (min r over the seven indices, sign of det_jd) at pose, in closed form."""
    ind, lim = robot.indices(np.asarray(pose)), Limits()
    return (min(abs(ind.det_jd[0]) / lim.det_jd_limit,
                float(np.min(ind.omega_deg[0])) / lim.omega_limit_deg),
            float(np.sign(ind.det_jd[0])))


def walk(robot: Robot, start: np.ndarray, cmds: list, every_m: float = 2.5e-4) -> list:
    """Walk the physical path through the commands: r and det sign every <= every_m of a step."""
    pose, prev, seen = np.array(start), None, []
    for c in cmds:
        c = np.array(c)
        n = 1 if prev is None else max(1, int(math.ceil(np.max(np.abs(c - prev)) / every_m)))
        for k in range(1, n + 1):
            q = c if prev is None else prev + (c - prev) * (k / n)
            pose = robot.track(pose, q, 12)
            assert np.allclose(robot.inverse(pose)[0], q, atol=1e-9), 'the path lost the branch'
            seen.append(r_min(robot, pose))
        prev = c
    return seen


def test_a_jump_in_the_reference_is_caught_up_with_at_bounded_speed(robot: Robot, gov) -> None:
    """A 30 mm step of a safe reference: never one jump, then the reference again, exactly."""
    poses = fine('TT7')
    q = robot.inverse(poses)
    far = int(np.argmax(np.max(np.abs(q - q[0]), axis=1) > 0.03))
    gov.start(q[0], poses[0])
    outs = [gov.step(tuple(q[0].tolist()), tuple(poses[0].tolist()), None) for _ in range(5)]
    outs += [gov.step(tuple(q[far].tolist()), tuple(poses[far].tolist()), None)
             for _ in range(200)]
    cmds = np.array([o.q for o in outs])
    assert np.max(np.abs(np.diff(cmds, axis=0))) <= VMAX * (1 + 1e-9)
    assert any('jumped' in o.reason for o in outs)
    assert outs[-1].mode == Mode.FOLLOWING and outs[-1].q == tuple(q[far].tolist())


def test_hops_near_the_limit_never_cross_it_between_samples(robot: Robot, gov) -> None:
    """A reference hopping between rows near the limit: every point between commands is safe."""
    poses = fine('TT5')
    rs = np.array([r_min(robot, p)[0] for p in poses])
    near = np.flatnonzero((rs > 0.7) & (rs < 1.6))
    rng = np.random.default_rng(3)
    rows = [int(near[0])] + [int(rng.choice(near)) for _ in range(12)]
    q = robot.inverse(poses)
    k0 = int(near[0]) - 200
    gov.start(q[k0], poses[k0])
    seq = list(range(k0, rows[0])) + [k for k in rows for _ in range(40)]
    outs = [gov.step(tuple(q[k].tolist()), None, None) for k in seq]
    cmds = [o.q for o in outs]
    steps = np.max(np.abs(np.diff(np.array(cmds), axis=0)), axis=1)
    assert np.all(steps <= CFG.max_jump_m + 1e-12)
    seen = walk(robot, poses[k0], cmds)
    sign = r_min(robot, poses[k0])[1]
    assert all(s == sign for _, s in seen)                  # never another assembly mode
    assert min(r for r, _ in seen) >= 1.0, min(r for r, _ in seen)
    assert any(o.mode != Mode.FOLLOWING for o in outs)      # the hops did reach the limit


def test_a_glitching_encoder_during_a_stop_moves_the_command_boundedly(
        robot: Robot, gov) -> None:
    """Told to hold, the command goes where the robot is, one bounded step at a time."""
    poses = fine('TT7')
    q = robot.inverse(poses)
    gov.start(q[0], poses[0])
    true = q[0] + 0.003                                    # the robot sits 3 mm away
    glitches = [true + 0.05, [math.nan] * 4, true - 0.2, true, [math.inf, 0.7, 0.7, 0.7]]
    outs = []
    for k in range(300):
        meas = glitches[k % len(glitches)]
        outs.append(gov.step(tuple(q[0].tolist()), None, tuple(np.asarray(meas).tolist()),
                             hold='the monitor holds a stop'))
    cmds = np.array([o.q for o in outs])
    assert all(o.mode == Mode.HOLDING for o in outs)
    assert np.max(np.abs(np.diff(np.vstack([q[0], cmds]), axis=0))) <= VMAX * (1 + 1e-9)
    g = robot.geometry
    assert np.all(cmds >= np.array(g.q_min)) and np.all(cmds <= np.array(g.q_max))
    assert np.max(np.abs(cmds - true)) <= 0.003 + 1e-12      # never past the robot, towards it
    assert np.max(np.abs(cmds[-1] - true)) <= 1e-9         # and it got there


@pytest.mark.parametrize('kind', ['python', 'compiled'])
def test_a_command_inside_the_margin_recovers(robot: Robot, kind: str) -> None:
    """Started just above the limit, deep inside a 0.3 margin: it climbs out, never deeper."""
    poses = fine('TT5')
    rs = np.array([r_min(robot, p)[0] for p in poses])
    k = int(np.argmax(rs < 1.02))                          # above 1, far below 1 + 0.3
    q = robot.inverse(poses)
    gov = build(robot, kind, GovernorConfig(margin_floor=0.3))
    gov.start(q[k], poses[k])
    outs = [gov.step(tuple(q[k].tolist()), None, None) for _ in range(20)]
    outs += [gov.step(tuple(q[j].tolist()), None, None) for j in range(k, k - 600, -1)]
    r_cmd = [o.r_cmd for o in outs]
    assert min(r_cmd) >= rs[k] - 1e-6                       # never deeper than it started
    climbing = [o for o in outs if 'recovering' in o.reason]
    assert len(climbing) >= 2                               # it took steps to climb out
    assert outs[-1].mode == Mode.FOLLOWING                  # back on the reference


def test_dither_faster_than_the_command_no_jump_and_no_chatter_of_its_own(
        robot: Robot, gov) -> None:
    """
    A reference dithering across the limit at 8 Hz, faster than max_speed_m_s.

    The command keeps its speed bound in every mode but FOLLOWING, and its own moves change
    the deviation's sign at most max_sign_changes_per_s in any 1 s window. (A reference that
    itself crosses the command faster than the command may move flips the sign; the command
    cannot stay on one side at bounded speed: those flips are the reference's, not counted.)
    """
    poses = fine('TT5')
    rs = np.array([r_min(robot, p)[0] for p in poses])
    k = int(np.argmax(rs < 1.0))
    q = robot.inverse(poses)
    wobble = [k - 60 + int(round(90 * math.sin(j / 4.0) ** 2)) for j in range(800)]
    gov.start(q[k - 300], poses[k - 300])
    seq = list(range(k - 300, k - 60)) + wobble
    outs = [gov.step(tuple(q[j].tolist()), None, None) for j in seq]
    ref = np.array([q[j] for j in seq])
    assert np.max(np.abs(np.diff(ref, axis=0))) > 1.1 * VMAX   # the reference is faster
    cmds = np.array([o.q for o in outs])
    steps = np.max(np.abs(np.diff(cmds, axis=0)), axis=1)
    modified = np.array([o.mode != Mode.FOLLOWING for o in outs[1:]])
    assert modified.sum() > 400
    assert np.all(steps[modified] <= VMAX * (1 + 1e-9)), steps[modified].max()
    for i in range(4):
        own = []                     # the command crossed the reference by its own move
        for n in range(1, len(outs)):
            before, after = cmds[n - 1, i] - ref[n, i], cmds[n, i] - ref[n, i]
            if abs(before) >= 1e-7 and abs(after) >= 1e-7 and before * after < 0:
                own.append(n * CFG.period_s)
        for t0 in own:
            in_window = [t for t in own if t0 <= t < t0 + 1.0]
            assert len(in_window) <= CFG.max_sign_changes_per_s, (i, t0, in_window)


def test_a_wrong_or_non_finite_pose_is_solved_not_trusted(robot: Robot) -> None:
    """A reference pose that is NaN or not q_ref's own: the same commands as with no pose."""
    poses = fine('TT1')[500:1100]
    q = robot.inverse(poses)
    g = robot.geometry
    runs = []
    for pose_of in (lambda k: None, lambda k: [math.nan] * 4,
                    lambda k: poses[max(k - 40, 0)].tolist()):
        kin = arithmetic('compiled', robot.single.base, robot.single.plat)
        for gv in (Governor(kin, CFG, g.q_min, g.q_max),
                   make_governor(kin, CFG, g.q_min, g.q_max)):
            gv.start(q[0], poses[0])
            runs.append(np.array([gv.step(tuple(q[k].tolist()), pose_of(k), None).q
                                  for k in range(len(q))]))
    assert any(np.max(np.abs(runs[0] - q), axis=1) > 1e-4)   # the run did deviate
    for other in runs[1:]:
        assert np.allclose(other, runs[0], atol=1e-9, rtol=0.0)


def test_one_glitched_sample_does_not_lose_the_reference(robot: Robot, gov) -> None:
    """A single finite, in-stroke glitch of q_ref on a safe reference: back to it at once."""
    poses = fine('TT7')
    q = robot.inverse(poses)[:600]
    glitch = np.array([1.0658, 0.9166, 0.801, 0.6344])      # the attack's, inside the strokes
    g = robot.geometry
    assert np.all(glitch > np.array(g.q_min)) and np.all(glitch < np.array(g.q_max))
    gov.start(q[0], poses[0])
    outs = [gov.step(tuple((glitch if k == 100 else q[k]).tolist()), None, None)
            for k in range(len(q))]
    assert all(o.mode == Mode.FOLLOWING for o in outs[110:])   # back on it within 0.1 s
    assert outs[-1].q == tuple(q[-1].tolist())
    cmds = np.array([o.q for o in outs])
    assert np.max(np.abs(np.diff(cmds[99:111], axis=0))) <= VMAX * (1 + 1e-9)   # no jump


def test_a_pose_on_another_assembly_mode_is_judged_once_not_tracked(robot: Robot, gov) -> None:
    """A given pose that is q_ref's exactly but on another mode: held for it, then resumed."""
    poses = fine('TT7')
    q = robot.inverse(poses)[:1200]
    sign = math.copysign(1.0, robot.indices(poses[0]).det_jd[0])
    k, other = None, None
    for k in range(0, len(q), 50):
        fk = robot.forward(q[k])
        for p in fk.poses[fk.feasible]:
            if math.copysign(1.0, robot.indices(p).det_jd[0]) != sign:
                other = p
                break
        if other is not None:
            break
    assert other is not None, 'no other assembly mode found for the test'
    assert np.allclose(robot.inverse(other)[0], q[k], atol=1e-9)
    gov.start(q[0], poses[0])
    outs = [gov.step(tuple(q[j].tolist()), tuple((other if j == k else poses[j]).tolist()), None)
            for j in range(len(q))]
    assert outs[k].mode == Mode.HOLDING and 'assembly mode' in outs[k].reason
    assert all(o.mode == Mode.FOLLOWING for o in outs[1:k] + outs[k + 5:]), \
        [(j, o.reason) for j, o in enumerate(outs) if o.mode != Mode.FOLLOWING][:5]
    assert outs[-1].q == tuple(q[-1].tolist())


@pytest.mark.parametrize('args', [((0.7,) * 3, None, None), ((0.7,) * 4, (0.0,) * 5, None),
                                  ((0.7,) * 4, None, (0.7,) * 2), (None, None, None),
                                  ('abcd', None, None), ((0.7,) * 4, None, None, 1)])
def test_inputs_of_the_wrong_length_are_refused_by_both_steps(robot: Robot, gov,
                                                              args: tuple) -> None:
    q0 = robot.inverse(fine('TT7')[:1])[0]
    gov.start(q0, fine('TT7')[0])
    with pytest.raises(ValueError, match='4 values|a str'):
        gov.step(*args)
