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

"""Mocap pose and joint-state conversion to robot coordinates."""

from __future__ import annotations

import math

import numpy as np
from pr_singularity_monitor.kinematics import quaternion_from_angles, rotation
from pr_singularity_monitor.monitoring.pose_input import (InputError, joint_lengths, platform_pose,
                                                          Transform)
import pytest

IDENT = Transform.identity()


def test_identity_transforms_give_the_pose_back() -> None:
    x = np.array([0.05, 0.71, math.radians(10), math.radians(-20)])
    got = platform_pose((x[0], 0.0, x[1]), quaternion_from_angles(x[2], x[3]), IDENT, IDENT)
    np.testing.assert_allclose(got.x, x, atol=1e-12)
    assert got.y_offset == 0.0 and got.off_model_rad < 1e-7


def test_y_up_mocap_frame_and_body_offset() -> None:
    """
    Check a Y-up mocap frame and a body offset.

    OptiTrack streams Y-up by default: the base (z up) sees the mocap frame rotated about x.
    """
    x = np.array([0.05, 0.71, math.radians(10), math.radians(-20)])
    half = math.radians(90) / 2
    mocap_to_base = Transform.from_xyz_quat([0.01, 0.0, -0.02, math.sin(half), 0, 0,
                                             math.cos(half)])
    offset = np.array([0.0, 0.0, 0.03])            # rigid body 3 cm above O_m, in O_m's frame
    body_to_platform = Transform.from_xyz_quat([*(-offset), 0, 0, 0, 1])
    # Ground truth: where the body is, expressed in the mocap frame.
    r_platform = rotation(x[2], x[3])
    body_in_base = np.array([x[0], 0.0, x[1]]) + r_platform @ offset
    base_to_mocap_rot = mocap_to_base.rotation.T
    body_in_mocap = base_to_mocap_rot @ (body_in_base - mocap_to_base.translation)
    rot_in_mocap = base_to_mocap_rot @ r_platform
    quat = _quat_from_matrix(rot_in_mocap)
    got = platform_pose(body_in_mocap, quat, mocap_to_base, body_to_platform)
    np.testing.assert_allclose(got.x, x, atol=1e-12)
    assert abs(got.y_offset) < 1e-12


def _quat_from_matrix(m: np.ndarray) -> np.ndarray:
    w = math.sqrt(max(0.0, 1 + m[0, 0] + m[1, 1] + m[2, 2])) / 2
    return np.array([(m[2, 1] - m[1, 2]) / (4 * w), (m[0, 2] - m[2, 0]) / (4 * w),
                     (m[1, 0] - m[0, 1]) / (4 * w), w])


def test_out_of_model_parts_are_reported() -> None:
    half = math.radians(4) / 2
    got = platform_pose((0.0, 0.02, 0.7), (math.sin(half), 0, 0, math.cos(half)), IDENT, IDENT)
    assert got.y_offset == pytest.approx(0.02)
    assert math.degrees(got.off_model_rad) == pytest.approx(4.0, rel=1e-6)


@pytest.mark.parametrize(('pos', 'quat', 'match'), [
    ((math.nan, 0, 0.7), (0, 0, 0, 1), 'NaN'),
    ((0, 0, 0.7), (0, 0, 0, 0), 'norm'),
    ((0, 0, 0.7), (0, 0, 0, 1.5), 'norm'),
    ((0, 0, math.inf), (0, 0, 0, 1), 'NaN'),
])
def test_bad_poses_raise(pos, quat, match: str) -> None:
    with pytest.raises(InputError, match=match):
        platform_pose(pos, quat, IDENT, IDENT)


def test_transform_validation() -> None:
    with pytest.raises(InputError, match='7 finite'):
        Transform.from_xyz_quat([0, 0, 0, 0, 0, 1])
    with pytest.raises(InputError, match='unit length'):
        Transform.from_xyz_quat([0, 0, 0, 0, 0, 0, 2])


WANTED = ('q13', 'q23', 'q33', 'q42')


def test_joint_lengths_by_name() -> None:
    names = ['other', 'q42', 'q13', 'q33', 'q23']
    q = joint_lengths(names, [9.0, 0.74, 0.71, 0.73, 0.72], WANTED)
    np.testing.assert_array_equal(q, [0.71, 0.72, 0.73, 0.74])


@pytest.mark.parametrize(('names', 'positions', 'match'), [
    (['q13', 'q23', 'q33'], [0.7, 0.7, 0.7], 'lacks joint'),
    (['q13', 'q23', 'q33', 'q42'], [0.7, 0.7, 0.7], '4 names but 3'),
    (['q13', 'q13', 'q23', 'q33', 'q42'], [0.7] * 5, 'repeats'),
    (['q13', 'q23', 'q33', 'q42'], [0.7, math.nan, 0.7, 0.7], 'NaN'),
    (['q13', 'q23', 'q33', 'q42'], [0.7, -0.1, 0.7, 0.7], '> 0'),
])
def test_bad_joint_states_raise(names, positions, match: str) -> None:
    with pytest.raises(InputError, match=match):
        joint_lengths(names, positions, WANTED)


def test_joint_order_is_per_names_and_errors_are_not_remembered() -> None:
    """The name lookup is cached per list of names: a reordered list, a bad one, then good."""
    a = joint_lengths(['q13', 'q23', 'q33', 'q42'], [0.71, 0.72, 0.73, 0.74], WANTED)
    b = joint_lengths(['q42', 'q33', 'q23', 'q13'], [0.71, 0.72, 0.73, 0.74], WANTED)
    assert a == (0.71, 0.72, 0.73, 0.74)
    assert b == (0.74, 0.73, 0.72, 0.71)
    for _ in range(3):      # the same bad names raise every time, not only the first
        with pytest.raises(InputError, match='repeats'):
            joint_lengths(['q13', 'q13', 'q33', 'q42'], [0.7] * 4, WANTED)
    assert joint_lengths(['q42', 'q33', 'q23', 'q13'], [0.6, 0.7, 0.8, 0.9], WANTED) == (
        0.9, 0.8, 0.7, 0.6)


def test_joint_names_that_are_not_strings_are_an_input_error() -> None:
    with pytest.raises(InputError, match='strings'):
        joint_lengths(['q13', ['x'], 'q33', 'q42'], [0.7] * 4, WANTED)
