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
Forward kinematics: complete, exact, and true to the paper's assembly-mode counts.

Complete against a dense multistart Newton oracle, exact, and checked against the paper's
assembly-mode counts (sec. 4.4).
"""

from __future__ import annotations

import math

from conftest import random_poses
import numpy as np
from pr_singularity_monitor.bench.benchmarks import multistart_forward
from pr_singularity_monitor.kinematics import Robot
from pr_singularity_monitor.paper import PAPER_ASSEMBLY_MODES, PUBLISHED_END_POSES
import pytest


def wrap(a: np.ndarray) -> np.ndarray:
    return (a + math.pi) % (2 * math.pi) - math.pi


def oracle(robot: Robot, q: np.ndarray, starts: int, seed: int) -> np.ndarray:
    """Slow, test-only oracle: Newton from many random starts (shared with the benchmark)."""
    return np.array(multistart_forward(robot, q, starts, seed)).reshape(-1, 4)


def distance(a: np.ndarray, b: np.ndarray) -> float:
    d = a - b
    d[2:] = wrap(d[2:])
    return float(np.max(np.abs(d)))


SYMMETRIC = np.array([[0.1, 0.7, 0.0, 0.0], [0.0, 0.7, math.radians(15), 0.0],
                      [-0.1, 0.75, math.radians(-15), 0.0], [0.0, 0.7, 0.0, math.radians(20)]])


def test_forward_is_complete_and_exact(robot: Robot) -> None:
    poses = np.vstack([SYMMETRIC, random_poses(200, seed=21)])
    missed = []
    for k, pose in enumerate(poses):
        q = robot.inverse(pose)[0]
        sol = robot.forward(q)
        assert sol.reason == ''
        assert np.all(sol.residual_m <= 1e-9)
        np.testing.assert_allclose(robot.inverse(sol.poses), np.repeat(q[None], len(sol.poses), 0),
                                   rtol=0, atol=1e-9)
        assert any(distance(pose, p) < 1e-7 for p in sol.poses), f'pose {k} itself not found'
        for p in oracle(robot, q, starts=300, seed=k):
            if not any(distance(p, s) < 1e-6 for s in sol.poses):
                missed.append((k, p))
    assert not missed, f'{len(missed)} oracle solutions missing, e.g. {missed[:3]}'


def test_solutions_come_in_mirror_pairs(robot: Robot) -> None:
    for pose in random_poses(20, seed=22):
        sol = robot.forward(robot.inverse(pose)[0])
        for x, z, th, ps in sol.poses:
            mirror = np.array([x, -z, -th, ps])
            assert any(distance(mirror, p) < 1e-7 for p in sol.poses)
        assert np.all(sol.feasible <= (sol.poses[:, 1] > 0))


@pytest.mark.parametrize('name', ['ACT1', 'ACT2', 'ACT3'])
def test_real_solution_counts_match_the_paper(robot: Robot, name: str) -> None:
    p = next(p for p in PUBLISHED_END_POSES if p.name == name)
    q = robot.inverse([p.x, p.z, math.radians(p.theta_deg), math.radians(p.psi_deg)])[0]
    sol = robot.forward(q)
    assert len(sol.poses) == PAPER_ASSEMBLY_MODES[name][0]


@pytest.mark.parametrize(('q', 'match'), [
    ([np.nan, 0.7, 0.7, 0.7], 'finite'),
    ([-0.7, 0.7, 0.7, 0.7], '> 0'),
    ([0.1, 0.1, 0.1, 0.1], 'strokes'),
    ([0.5, 1.05, 0.5, 1.05], 'unreachable'),
    ([0.7, 0.7, 0.7], 'finite'),
])
def test_bad_q_gives_an_empty_result_with_a_reason(robot: Robot, q, match: str) -> None:
    sol = robot.forward(q)
    assert len(sol.poses) == 0 and match in sol.reason


def test_track_follows_a_smooth_trajectory_without_branch_jumps(robot: Robot) -> None:
    from pr_singularity_monitor.sim.trajectories import BY_NAME

    poses = BY_NAME['TT6'].poses()
    tracked = poses[0]
    for pose in poses[1:]:
        tracked = robot.track(tracked, robot.inverse(pose)[0])
        assert distance(tracked, pose) < 1e-9
