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
Platform orientation of eq. (14), R = Ry(theta) Rz(psi), and quaternion conversions.

Quaternions are scalar-last (x, y, z, w), the order of geometry_msgs/Quaternion. All functions
take arrays with any leading shape and broadcast.
"""

from __future__ import annotations

import typing

import numpy as np


def rotation(theta: np.ndarray, psi: np.ndarray) -> np.ndarray:
    """R(theta, psi) of eq. (14), shape (..., 3, 3)."""
    ct, st, cp, sp = np.cos(theta), np.sin(theta), np.cos(psi), np.sin(psi)
    zero = np.zeros_like(ct)
    return np.stack([
        np.stack([ct * cp, -ct * sp, st], axis=-1),
        np.stack([sp, cp, zero], axis=-1),
        np.stack([-st * cp, st * sp, ct], axis=-1),
    ], axis=-2)


def rotation_derivatives(theta: np.ndarray, psi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """dR/dtheta and dR/dpsi of eq. (14), each of shape (..., 3, 3)."""
    ct, st, cp, sp = np.cos(theta), np.sin(theta), np.cos(psi), np.sin(psi)
    zero = np.zeros_like(ct)
    d_theta = np.stack([
        np.stack([-st * cp, st * sp, ct], axis=-1),
        np.stack([zero, zero, zero], axis=-1),
        np.stack([-ct * cp, ct * sp, -st], axis=-1),
    ], axis=-2)
    d_psi = np.stack([
        np.stack([-ct * sp, -ct * cp, zero], axis=-1),
        np.stack([cp, -sp, zero], axis=-1),
        np.stack([st * sp, st * cp, zero], axis=-1),
    ], axis=-2)
    return d_theta, d_psi


def angular_velocity(theta: np.ndarray, theta_dot: np.ndarray, psi_dot: np.ndarray) -> np.ndarray:
    """
    Return the platform angular velocity of eq. (19).

    (sin(theta) psi_dot, theta_dot, cos(theta) psi_dot).
    """
    return np.stack([np.sin(theta) * psi_dot, theta_dot, np.cos(theta) * psi_dot], axis=-1)


def quaternion_from_angles(theta: np.ndarray, psi: np.ndarray) -> np.ndarray:
    """Return the unit quaternion (x, y, z, w) of Ry(theta) Rz(psi), shape (..., 4)."""
    ht, hp = np.asarray(theta) / 2.0, np.asarray(psi) / 2.0
    ct, st, cp, sp = np.cos(ht), np.sin(ht), np.cos(hp), np.sin(hp)
    # q_y(theta) * q_z(psi) with q_y = (0, st, 0, ct) and q_z = (0, 0, sp, cp).
    return np.stack([st * sp, st * cp, ct * sp, ct * cp], axis=-1)


def matrix_from_quaternion(quat: np.ndarray) -> np.ndarray:
    """Rotation matrix of a unit quaternion (x, y, z, w), shape (..., 3, 3)."""
    x, y, z, w = np.moveaxis(np.asarray(quat, dtype=float), -1, 0)
    return np.stack([
        np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)], axis=-1),
        np.stack([2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)], axis=-1),
        np.stack([2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)], axis=-1),
    ], axis=-2)


class AnglesFromRotation(typing.NamedTuple):
    """
    (theta, psi) of the nearest rotation of the robot's set, and the input's distance from it.

    How far the input was from that rotation is off_model_rad.
    """

    theta: np.ndarray
    psi: np.ndarray
    off_model_rad: np.ndarray  # rotation angle of R_model^T R_measured (rad): 0 when R = Ry Rz


def angles_from_matrix(matrix: np.ndarray) -> AnglesFromRotation:
    """
    Project a rotation onto Ry(theta) Rz(psi) and report the part the robot cannot produce.

    psi comes from row 2 (R[1,0] = sin psi, R[1,1] = cos psi) and theta from column 3
    (R[0,2] = sin theta, R[2,2] = cos theta); for a rotation of the robot's set these are exact.
    The residual rotation angle between the model rotation and the input is returned so that a
    caller can reject measurements outside the 2-DOF set instead of silently dropping the rest.
    """
    m = np.asarray(matrix, dtype=float)
    psi = np.arctan2(m[..., 1, 0], m[..., 1, 1])
    theta = np.arctan2(m[..., 0, 2], m[..., 2, 2])
    model = rotation(theta, psi)
    rel = np.einsum('...ji,...jk->...ik', model, m)
    trace = np.trace(rel, axis1=-2, axis2=-1)
    skew = np.stack([rel[..., 2, 1] - rel[..., 1, 2], rel[..., 0, 2] - rel[..., 2, 0],
                     rel[..., 1, 0] - rel[..., 0, 1]], axis=-1)
    off = np.arctan2(np.linalg.norm(skew, axis=-1), trace - 1.0)
    return AnglesFromRotation(theta, psi, off)


def angles_from_quaternion(quat: np.ndarray) -> AnglesFromRotation:
    """
    (theta, psi) and off-model angle of a quaternion (x, y, z, w); it is normalised first.

    Raises ValueError for a non-finite or zero-norm quaternion.
    """
    q = np.asarray(quat, dtype=float)
    norm = np.linalg.norm(q, axis=-1, keepdims=True)
    if not np.all(np.isfinite(q)) or np.any(norm < 1e-9):
        raise ValueError('quaternion must be finite with non-zero norm')
    return angles_from_matrix(matrix_from_quaternion(q / norm))
