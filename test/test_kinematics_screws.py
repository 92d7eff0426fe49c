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
Output Twist Screws against the paper's own equations (6), (17), (18), (20).

The product computes each OTS from the adjugate of dq/dX; these tests rebuild it from the
paper's definitions: the TWS of eq. (17) and the 5-unknown nonlinear system solved by
scipy.optimize.root, independently of the Jacobian code.
"""

from __future__ import annotations

import itertools

from conftest import random_poses
import numpy as np
from pr_singularity_monitor.kinematics import PAIRS, Robot, rotation
import pytest
from scipy.optimize import root


def transmission_wrenches(robot: Robot, pose: np.ndarray) -> np.ndarray:
    """Return the unit TWS of eq. (17) at O_m, rows (z_j; r_j x z_j), limb 4 (z_41; 0)."""
    legs = robot.legs(pose)[0]
    z = legs / np.linalg.norm(legs, axis=1, keepdims=True)
    r = (rotation(pose[2], pose[3]) @ robot.geometry.platform_points.T).T
    return np.hstack([z, np.cross(r, z)])


def reciprocal(twist: np.ndarray, wrench: np.ndarray) -> float:
    """Reciprocal product (w; v) o (f; m) = w . m + v . f."""
    return float(twist[:3] @ wrench[3:] + twist[3:] @ wrench[:3])


def paper_ots_system(robot: Robot, pose: np.ndarray, i: int, start: np.ndarray) -> np.ndarray:
    """Solve eqs. (6), (18), (20) and v_y = 0 for OTS i: unknowns (wx, wy, wz, vx, vz)."""
    tws = transmission_wrenches(robot, pose)
    locked = [j for j in range(4) if j != i]
    theta = pose[2]

    def equations(u: np.ndarray) -> np.ndarray:
        twist = np.array([u[0], u[1], u[2], u[3], 0.0, u[4]])
        return np.array([
            *(reciprocal(twist, tws[j]) for j in locked),
            u[0] ** 2 + u[1] ** 2 + u[2] ** 2 - 1.0,
            u[0] * np.cos(theta) - np.sin(theta) * u[2],
        ])

    sol = root(equations, start, method='hybr', tol=1e-13)
    # hybr may report "xtol too small" once it sits on the root; the residual is what counts.
    np.testing.assert_allclose(equations(sol.x), 0.0, atol=1e-11, err_msg=sol.message)
    return sol.x


def test_ots_satisfy_eqs_6_18_20(robot: Robot) -> None:
    poses = random_poses(50, seed=7)
    ind = robot.indices(poses)
    for k, pose in enumerate(poses):
        tws = transmission_wrenches(robot, pose)
        for i in range(4):
            w, v = ind.ots_w[k, i], ind.ots_v[k, i]
            twist = np.concatenate([w, v])
            assert abs(np.linalg.norm(w) - 1.0) < 1e-12                     # eq. (18)
            assert abs(w[0] * np.cos(pose[2]) - np.sin(pose[2]) * w[2]) < 1e-12  # eq. (20)
            assert v[1] == 0.0                                              # v_y = 0 at O_m
            for j in range(4):
                product = reciprocal(twist, tws[j])
                if j == i:
                    assert abs(product) > 1e-6     # the free actuator moves
                else:
                    assert abs(product) < 1e-12    # eq. (6): locked actuators do not


def test_ots_equal_the_paper_nonlinear_system(robot: Robot) -> None:
    poses = random_poses(25, seed=8)
    ind = robot.indices(poses)
    rng = np.random.default_rng(9)
    for k, pose in enumerate(poses):
        for i in range(4):
            ours = np.array([*ind.ots_w[k, i], ind.ots_v[k, i, 0], ind.ots_v[k, i, 2]])
            start = ours * rng.choice([-1.0, 1.0]) + rng.normal(0.0, 0.3, 5)
            theirs = paper_ots_system(robot, pose, i, start)
            sign = np.sign(theirs[:3] @ ours[:3])
            np.testing.assert_allclose(theirs * sign, ours, atol=1e-9)


def test_omega_is_the_acute_axis_angle(robot: Robot) -> None:
    poses = random_poses(100, seed=10)
    ind = robot.indices(poses)
    assert np.all((ind.omega_deg >= 0.0) & (ind.omega_deg <= 90.0))
    for p, (i, j) in enumerate(PAIRS):
        dot = np.abs(np.einsum('nk,nk->n', ind.ots_w[:, i], ind.ots_w[:, j]))
        np.testing.assert_allclose(ind.omega_deg[:, p], np.degrees(np.arccos(np.clip(dot, 0, 1))),
                                   atol=1e-6)
    np.testing.assert_array_equal(ind.omega_min_deg, ind.omega_deg.min(axis=1))
    dominant = [PAIRS[int(np.argmin(row))] for row in ind.omega_deg]
    np.testing.assert_array_equal(ind.dominant_pair, np.array(dominant) + 1)


def test_linear_gap_compares_pair_in_same_orientation(robot: Robot) -> None:
    poses = random_poses(50, seed=11)
    ind = robot.indices(poses)
    for k in range(len(poses)):
        i, j = ind.dominant_pair[k] - 1
        gaps = [np.linalg.norm(ind.ots_v[k, i] - s * ind.ots_v[k, j]) for s in (1.0, -1.0)]
        sign = np.sign(ind.ots_w[k, i] @ ind.ots_w[k, j])
        expected = gaps[0] if sign >= 0 else gaps[1]
        assert ind.linear_gap[k] == pytest.approx(expected, abs=1e-12)


def test_pairs_cover_all_combinations() -> None:
    assert list(PAIRS) == list(itertools.combinations(range(4), 2))
