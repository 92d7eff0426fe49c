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

"""Eq. (14) rotation, eq. (19) angular velocity and the quaternion <-> (theta, psi) helpers."""

from __future__ import annotations

import numpy as np
from pr_singularity_monitor.kinematics import (
    angles_from_matrix,
    angles_from_quaternion,
    angular_velocity,
    matrix_from_quaternion,
    quaternion_from_angles,
    rotation,
)
from pr_singularity_monitor.kinematics.rotation import rotation_derivatives
import pytest


def ry(a: float) -> np.ndarray:
    return np.array([[np.cos(a), 0, np.sin(a)], [0, 1, 0], [-np.sin(a), 0, np.cos(a)]])


def rz(a: float) -> np.ndarray:
    return np.array([[np.cos(a), -np.sin(a), 0], [np.sin(a), np.cos(a), 0], [0, 0, 1]])


ANGLES = np.random.default_rng(12).uniform(-1.2, 1.2, (30, 2))


def test_rotation_is_ry_times_rz() -> None:
    for th, ps in ANGLES:
        np.testing.assert_allclose(rotation(th, ps), ry(th) @ rz(ps), atol=1e-15)


def test_derivatives_and_angular_velocity() -> None:
    h = 1e-6
    for th, ps in ANGLES[:10]:
        d_th, d_ps = rotation_derivatives(th, ps)
        np.testing.assert_allclose(d_th, (rotation(th + h, ps) - rotation(th - h, ps)) / (2 * h),
                                   atol=1e-9)
        np.testing.assert_allclose(d_ps, (rotation(th, ps + h) - rotation(th, ps - h)) / (2 * h),
                                   atol=1e-9)
        th_dot, ps_dot = 0.3, -0.7
        r_dot = d_th * th_dot + d_ps * ps_dot
        skew = r_dot @ rotation(th, ps).T
        omega = np.array([skew[2, 1], skew[0, 2], skew[1, 0]])
        np.testing.assert_allclose(angular_velocity(th, th_dot, ps_dot), omega, atol=1e-12)


def test_quaternion_round_trip() -> None:
    quat = quaternion_from_angles(ANGLES[:, 0], ANGLES[:, 1])
    np.testing.assert_allclose(np.linalg.norm(quat, axis=1), 1.0)
    np.testing.assert_allclose(matrix_from_quaternion(quat), rotation(ANGLES[:, 0], ANGLES[:, 1]),
                               atol=1e-14)
    back = angles_from_quaternion(quat)
    np.testing.assert_allclose(back.theta, ANGLES[:, 0], atol=1e-12)
    np.testing.assert_allclose(back.psi, ANGLES[:, 1], atol=1e-12)
    np.testing.assert_allclose(back.off_model_rad, 0.0, atol=1e-7)
    back_scaled = angles_from_quaternion(-3.0 * quat)
    np.testing.assert_allclose(back_scaled.theta, ANGLES[:, 0], atol=1e-12)


def axis_rotation(axis: np.ndarray, a: float) -> np.ndarray:
    """Rodrigues: rotation by a about the unit axis."""
    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return np.eye(3) + np.sin(a) * k + (1 - np.cos(a)) * k @ k


@pytest.mark.parametrize('alpha', [0.01, 0.05, 0.2])
def test_rotation_outside_the_robot_set_is_reported(alpha: float) -> None:
    """Body rates of the set span (sin psi, cos psi, 0) and z; (cos psi, -sin psi, 0) leaves it."""
    for th, ps in ANGLES[:10]:
        normal = np.array([np.cos(ps), -np.sin(ps), 0.0])
        off_set = angles_from_matrix(rotation(th, ps) @ axis_rotation(normal, alpha))
        assert off_set.off_model_rad == pytest.approx(alpha, rel=0.05)
        tangent = np.array([np.sin(ps), np.cos(ps), 0.0])
        in_set = angles_from_matrix(rotation(th, ps) @ axis_rotation(tangent, alpha))
        assert in_set.off_model_rad < 1e-9
        assert in_set.theta == pytest.approx(th + alpha, abs=1e-9)


def test_bad_quaternions_are_refused() -> None:
    with pytest.raises(ValueError, match='non-zero'):
        angles_from_quaternion([0.0, 0.0, 0.0, 0.0])
    with pytest.raises(ValueError, match='finite'):
        angles_from_quaternion([np.nan, 0.0, 0.0, 1.0])
