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

"""Robot.pose_violations against an oracle written from the bounds: edges, NaN and inf."""

from __future__ import annotations

import math

import numpy as np
from pr_singularity_monitor.kinematics import Robot
import pytest

ROBOT = Robot.default()
G = ROBOT.geometry


def oracle(pose: list[float], q: list[float]) -> bool:
    """Return True when the pose and lengths are inside every bound (and finite)."""
    if not all(math.isfinite(v) for v in pose):
        return False
    ok = pose[1] >= G.z_min and abs(pose[2]) <= G.theta_max and abs(pose[3]) <= G.psi_max
    return ok and all(lo <= v <= hi for v, lo, hi in zip(q, G.q_min, G.q_max))


def test_random_poses_and_lengths_agree_with_the_oracle() -> None:
    rng = np.random.default_rng(7)
    specials = [math.nan, math.inf, -math.inf, 0.0, -0.0]
    for _ in range(5000):
        pose = [rng.uniform(-0.2, 0.2), rng.uniform(0.0, 1.0), rng.uniform(-1.3, 1.3),
                rng.uniform(-1.3, 1.3)]
        q = list(rng.uniform(0.4, 1.2, 4))
        if rng.random() < 0.2:
            (pose if rng.random() < 0.5 else q)[rng.integers(4)] = specials[rng.integers(5)]
        broken = ROBOT.pose_violations(pose, q)
        assert (not broken) == oracle(pose, q), (pose, q, broken)
        if not all(math.isfinite(v) for v in pose):
            assert broken == ['pose is not finite']


@pytest.mark.parametrize('k', range(4))
def test_the_bounds_themselves_are_inside_and_a_step_beyond_is_not(k: int) -> None:
    inside = [0.0, G.z_min, G.theta_max, -G.psi_max]
    q = [G.q_min[0], G.q_max[1], G.q_min[2], G.q_max[3]]
    assert ROBOT.pose_violations(inside, q) == []
    beyond = list(q)
    beyond[k] = math.nextafter(q[k], -math.inf if k % 2 == 0 else math.inf)
    assert len(ROBOT.pose_violations(inside, beyond)) == 1
    assert len(ROBOT.pose_violations([0.0, math.nextafter(G.z_min, 0.0), 0.0, 0.0],
                                     [0.7] * 4)) == 1
    assert ROBOT.pose_violations([0.0, math.inf, 0.0, 0.0], [0.7] * 4) == ['pose is not finite']


def test_other_lengths_take_the_itemised_path() -> None:
    """Only 4 + 4 values take the one-expression path; a NaN in a fifth value still counts."""
    assert ROBOT.pose_violations([0.0, 0.7, 0.0, 0.0, math.nan], [0.7] * 4) == [
        'pose is not finite']
    assert ROBOT.pose_violations([0.0, 0.7, 0.0, 0.0], [0.7] * 3) == []
