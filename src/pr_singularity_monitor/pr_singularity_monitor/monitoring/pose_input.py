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
Measured inputs to robot coordinates: mocap pose -> X = (x, z, theta, psi), joint states -> q.

Pure numpy; the monitor node hands message fields straight to these functions. Every part of a
measurement that the robot's model cannot represent (y offset, rotation outside Ry*Rz) is
returned, not dropped, so that the caller can reject it.
"""

from __future__ import annotations

import functools
import math
import typing

import numpy as np

from ..kinematics import angles_from_matrix, matrix_from_quaternion


class InputError(ValueError):
    """A measurement that cannot be turned into robot coordinates."""


class Transform(typing.NamedTuple):
    """A rigid transform: rotation matrix (3, 3) and translation (3,), metres."""

    rotation: np.ndarray
    translation: np.ndarray

    @classmethod
    def identity(cls) -> Transform:
        return cls(np.eye(3), np.zeros(3))

    @classmethod
    def from_xyz_quat(cls, values: typing.Sequence[float]) -> Transform:
        """From [x, y, z, qx, qy, qz, qw] (m; unit quaternion, normalised here)."""
        arr = np.asarray(values, dtype=float)
        if arr.shape != (7,) or not np.all(np.isfinite(arr)):
            raise InputError('a transform needs 7 finite numbers [x, y, z, qx, qy, qz, qw], '
                             f'got {list(values)}')
        norm = np.linalg.norm(arr[3:])
        if abs(norm - 1.0) > 1e-3:
            raise InputError(f'transform quaternion must be unit length, norm is {norm:.6f}')
        return cls(matrix_from_quaternion(arr[3:] / norm), arr[:3].copy())

    def compose(self, other: Transform) -> Transform:
        """Compose self * other (apply other first)."""
        return Transform(self.rotation @ other.rotation,
                         self.rotation @ other.translation + self.translation)


class PlatformPose(typing.NamedTuple):
    """A measured pose in robot coordinates, with what the model could not represent."""

    x: np.ndarray               # (4,) x_m (m), z_m (m), theta (rad), psi (rad)
    y_offset: float             # y of O_m in the base frame (m); the model has y_m = 0
    off_model_rad: float        # rotation left outside Ry(theta) Rz(psi) (rad)


def platform_pose(position: typing.Sequence[float], quaternion: typing.Sequence[float],
                  mocap_to_base: Transform, body_to_platform: Transform,
                  quat_norm_tol: float = 1e-2) -> PlatformPose:
    """
    Pose of O_m in O_f from the tracked rigid body's pose in the mocap frame.

    T_base_platform = T_base_mocap * T_mocap_body * T_body_platform. Raises InputError for a
    non-finite value or a quaternion whose norm is off 1 by more than quat_norm_tol.
    """
    pos = np.asarray(position, dtype=float)
    quat = np.asarray(quaternion, dtype=float)
    if pos.shape != (3,) or quat.shape != (4,):
        raise InputError('pose needs a 3-vector position and a 4-vector quaternion')
    if not (np.all(np.isfinite(pos)) and np.all(np.isfinite(quat))):
        raise InputError('pose has a NaN or infinite value')
    norm = float(np.linalg.norm(quat))
    if abs(norm - 1.0) > quat_norm_tol:
        raise InputError(f'pose quaternion norm {norm:.4f} is not 1 (tolerance {quat_norm_tol})')
    body = Transform(matrix_from_quaternion(quat / norm), pos)
    platform = mocap_to_base.compose(body).compose(body_to_platform)
    from_rotation = angles_from_matrix(platform.rotation)
    x = np.array([platform.translation[0], platform.translation[2],
                  from_rotation.theta, from_rotation.psi])
    return PlatformPose(x, float(platform.translation[1]), float(from_rotation.off_model_rad))


def joint_lengths(names: typing.Sequence[str], positions: typing.Sequence[float],
                  wanted: typing.Sequence[str]) -> tuple[float, ...]:
    """
    Pick the actuator lengths from a JointState by name; InputError on any mismatch.

    Other joints are ignored, as the ROS convention has every joint of a robot in one message.

    Plain floats: the monitor calls it for every joint state.
    """
    if len(names) != len(positions):
        raise InputError(f'joint state has {len(names)} names but {len(positions)} positions')
    try:
        order = joint_order(tuple(names), tuple(wanted))
    except TypeError as err:                    # a name that is no string (not from ROS)
        raise InputError(f'joint state names must be strings: {err}') from err
    return _pick(positions, order)


@functools.lru_cache(maxsize=64)
def joint_order(names: tuple[str, ...], wanted: tuple[str, ...]) -> tuple[int, ...]:
    """
    Return where each wanted joint is in names; InputError if repeated or missing.

    Cached: a publisher sends the same names in every message.
    """
    index: dict[str, int] = {}
    for k, name in enumerate(names):
        if name in index:
            raise InputError(f'joint state repeats joint name(s) {name}')
        index[name] = k
    missing = [w for w in wanted if w not in index]
    if missing:
        raise InputError(f"joint state lacks joint(s) {', '.join(missing)}")
    return tuple(index[w] for w in wanted)


def _pick(positions: typing.Sequence[float], order: tuple[int, ...]) -> tuple[float, ...]:
    """Return the positions at order as floats; InputError if not finite or not positive."""
    q = tuple([float(positions[k]) for k in order])
    if not all(map(math.isfinite, q)):
        raise InputError('joint state has a NaN or infinite position')
    if min(q) <= 0.0:
        raise InputError(f'actuator length must be > 0 m, got {list(q)}')
    return q


def stamp_seconds(stamp: typing.Any) -> float:
    """Convert a builtin_interfaces/Time (rclpy or rosbags message) to float seconds."""
    return stamp.sec + stamp.nanosec * 1e-9
