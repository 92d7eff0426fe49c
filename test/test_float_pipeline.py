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
The monitor's plain-float per-sample path against the array (numpy) path, on random poses.

Pose conversion, branch tracking and the indices of a judged sample agree to 1e-9.
"""

from __future__ import annotations

import math

from conftest import random_poses
import numpy as np
from pr_singularity_monitor.kinematics import quaternion_from_angles, Robot, rotation
from pr_singularity_monitor.monitoring.config import CoreConfig
from pr_singularity_monitor.monitoring.core import MonitorCore
from pr_singularity_monitor.monitoring.floats import PoseConverter, track
from pr_singularity_monitor.monitoring.pose_input import platform_pose, Transform
import pytest


def _random_transform(rng: np.random.Generator) -> Transform:
    axis = rng.normal(size=3)
    axis /= np.linalg.norm(axis)
    angle = rng.uniform(-math.pi, math.pi)
    quat = [*(axis * math.sin(angle / 2)), math.cos(angle / 2)]
    return Transform.from_xyz_quat([*rng.uniform(-0.5, 0.5, 3), *quat])


def test_pose_conversion_equals_the_array_path() -> None:
    rng = np.random.default_rng(3)
    for _ in range(200):
        base, body = _random_transform(rng), _random_transform(rng)
        position = rng.uniform(-1, 1, 3)
        quat = rng.normal(size=4)
        quat /= np.linalg.norm(quat)
        ours = PoseConverter(base, body).convert(*position, *quat)
        ref = platform_pose(position, quat, base, body)
        np.testing.assert_allclose(ours.pose[:2], ref.x[:2], atol=1e-9)
        # angles: compare the rotations they stand for (atan2 branches may differ by 2 pi)
        np.testing.assert_allclose(rotation(*ours.pose[2:]), rotation(*ref.x[2:]), atol=1e-9)
        assert ours.y_offset == pytest.approx(ref.y_offset, abs=1e-9)
        assert ours.off_model_rad == pytest.approx(ref.off_model_rad, abs=1e-7)


def test_branch_tracking_equals_the_array_newton(robot: Robot) -> None:
    poses = random_poses(300, seed=5)
    reachable = poses[robot.reachable(poses)]
    steps = np.random.default_rng(6).normal(scale=0.005, size=reachable.shape)
    for x, dx in zip(reachable, steps):
        q = robot.inverse(x + dx)[0]
        ours = track(robot.single.base, robot.single.plat, tuple(x), q)
        ref = robot.track(x, q, iterations=20)
        assert ours.residual_m < 1e-9
        np.testing.assert_allclose(ours.pose, ref, atol=1e-9)
        np.testing.assert_allclose(ours.pose, x + dx, atol=1e-9)


@pytest.mark.parametrize('source', ['both', 'encoders'])
def test_judged_samples_equal_the_array_indices(robot: Robot, source: str) -> None:
    """
    Check that judged samples equal the array indices.

    Each status of a moving random walk: pose, q, det_jd, Omega, encoder pose as the array
    core computes them for the same pose.
    """
    rng = np.random.default_rng(7)
    x = np.array([0.05, 0.72, 0.05, 0.1])
    core = MonitorCore(robot, CoreConfig(pose_source=source, initial_pose=tuple(x),
                                         stamps=CoreConfig().stamps.__class__(0.1, 0.05, 0.0)))
    t = 100.0
    for _ in range(300):
        x = x + rng.normal(scale=[0.001, 0.001, 0.003, 0.003])
        q = robot.inverse(x)[0]
        t += 0.008
        s_joint = core.on_joint_state(['q13', 'q23', 'q33', 'q42'], list(q), t, t, t)
        s_pose = core.on_pose('m', t, (x[0], 0.0, x[1]), tuple(quaternion_from_angles(x[2], x[3])),
                              t, t)
        status = s_joint if source == 'encoders' else s_pose
        ind = robot.indices(x)
        np.testing.assert_allclose(status.pose, x, atol=1e-9)
        np.testing.assert_allclose(status.q, ind.q[0], atol=1e-9)
        assert status.det_jd == pytest.approx(ind.det_jd[0], abs=1e-9)
        np.testing.assert_allclose(status.omega_deg, ind.omega_deg[0], atol=1e-9)
        np.testing.assert_allclose(status.encoder_pose, x, atol=1e-9)
