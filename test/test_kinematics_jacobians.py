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

"""J_D, J_I and det_jd in closed form against central finite differences."""

from __future__ import annotations

from conftest import random_poses
import numpy as np
from pr_singularity_monitor.kinematics import Robot
import pr_singularity_monitor.kinematics.robot as robot_module
import pytest

STEP = 1e-6


def central_difference(f, x: np.ndarray) -> np.ndarray:
    """Estimate d f / d x (m, n) of a vector function f: R^n -> R^m."""
    cols = []
    for k in range(len(x)):
        dx = np.zeros_like(x)
        dx[k] = STEP
        cols.append((f(x + dx) - f(x - dx)) / (2 * STEP))
    return np.stack(cols, axis=-1)


def test_forward_jacobian_matches_finite_differences(robot: Robot) -> None:
    poses = random_poses(50, seed=3)
    j_d, _ = robot.jacobians(poses)
    for k, pose in enumerate(poses):
        q = robot.inverse(pose)[0]
        fd = central_difference(lambda x, q=q: robot.residual(x, q)[0], pose)
        np.testing.assert_allclose(j_d[k], fd, rtol=0, atol=1e-8)


def test_inverse_jacobian_is_diag_2q(robot: Robot) -> None:
    poses = random_poses(20, seed=4)
    _, j_i = robot.jacobians(poses)
    for k, pose in enumerate(poses):
        q = robot.inverse(pose)[0]
        fd = central_difference(lambda qq, pose=pose: robot.residual(pose, qq)[0], q)
        np.testing.assert_allclose(j_i[k], fd, rtol=0, atol=1e-8)
        np.testing.assert_allclose(np.diag(j_i[k]), 2 * q)


def test_dq_dx_and_determinants(robot: Robot) -> None:
    poses = random_poses(50, seed=5)
    a = robot.dq_dx(poses)
    j_d, j_i = robot.jacobians(poses)
    ind = robot.indices(poses)
    for k, pose in enumerate(poses):
        fd = central_difference(lambda x: robot.inverse(x)[0], pose)
        np.testing.assert_allclose(a[k], fd, rtol=0, atol=1e-8)
        np.testing.assert_allclose(a[k], -np.linalg.solve(j_i[k], j_d[k]), atol=1e-12)
    np.testing.assert_allclose(ind.det_jd, np.linalg.det(np.linalg.solve(j_i, j_d)), rtol=1e-10)
    np.testing.assert_allclose(ind.det_jd_raw, np.linalg.det(j_d), rtol=1e-10)
    assert np.all(np.abs(ind.det_jd) > 0)


def test_batch_equals_single_pose_and_chunks(robot: Robot,
                                             monkeypatch: pytest.MonkeyPatch) -> None:
    poses = random_poses(37, seed=6)
    batch = robot.indices(poses)
    for k in (0, 17, 36):
        single = robot.indices(poses[k])
        assert single.det_jd.shape == (1,)
        assert single.omega_deg.shape == (1, 6)
        np.testing.assert_allclose(single.det_jd[0], batch.det_jd[k], rtol=1e-13)
        np.testing.assert_allclose(single.omega_deg[0], batch.omega_deg[k], rtol=1e-12)
    monkeypatch.setattr(robot_module, 'CHUNK', 8)
    chunked = robot.indices(poses)
    for field in batch._fields:
        assert_same_array(getattr(chunked, field), getattr(batch, field), field)
    lean = robot.indices(poses, screws=False)
    assert lean.ots_w is None and lean.ots_v is None
    for field in ('q', 'det_jd', 'det_jd_raw', 'omega_deg', 'dominant_pair', 'linear_gap'):
        assert_same_array(getattr(lean, field), getattr(batch, field), field)


def assert_same_array(got: np.ndarray, want: np.ndarray, field: str) -> None:
    """
    Assert the same shape; integers exact, floats within 1e-12.

    SIMD paths may differ by ~1e-16.
    """
    got, want = np.asarray(got), np.asarray(want)
    assert got.shape == want.shape and got.dtype == want.dtype, field
    if want.dtype.kind == 'f':
        np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-15, err_msg=field)
    else:
        np.testing.assert_array_equal(got, want, err_msg=field)


def test_bad_pose_shapes_are_refused(robot: Robot) -> None:
    with pytest.raises(ValueError, match='shape'):
        robot.indices(np.zeros(3))
    with pytest.raises(ValueError, match='shape'):
        robot.indices(np.zeros((2, 5)))


def test_single_pose_path_equals_the_batch(robot: Robot) -> None:
    """The monitor's plain-float hot path gives the vectorised core's results."""
    poses = np.vstack([random_poses(300, seed=9), [[0.1, 0.7, 0.0, 0.0]]])
    batch = robot.indices(poses)
    for k, pose in enumerate(poses):
        one = robot.single.indices(*(float(v) for v in pose))
        np.testing.assert_allclose(one.q, batch.q[k], rtol=1e-13)
        assert one.det_jd == pytest.approx(batch.det_jd[k], rel=1e-10, abs=1e-15)
        assert one.det_jd_raw == pytest.approx(batch.det_jd_raw[k], rel=1e-10, abs=1e-15)
        np.testing.assert_allclose(one.omega_deg, batch.omega_deg[k], atol=1e-9)
        assert one.dominant_pair == tuple(batch.dominant_pair[k])
        assert one.linear_gap == pytest.approx(batch.linear_gap[k], rel=1e-9, abs=1e-12)
