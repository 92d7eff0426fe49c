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
The per-sample arithmetic in plain Python floats.

Mocap pose -> (x, z, theta, psi) and Newton branch tracking q -> X. The monitor judges one sample
at a time, where numpy's per-call overhead (~1 us per tiny array operation) costs more than the
arithmetic itself. The array versions (pose_input.platform_pose, Robot.track) stay for offline
work; tests hold the two together.
"""

from __future__ import annotations

import math
import typing

from .pose_input import InputError, Transform
from ..kinematics.closed_form import adjugate, leg_rows

Matrix3 = tuple[float, float, float, float, float, float, float, float, float]  # row-major
Vector3 = tuple[float, float, float]
Pose = tuple[float, float, float, float]        # x_m (m), z_m (m), theta (rad), psi (rad)


class FloatTransform(typing.NamedTuple):
    rotation: Matrix3
    translation: Vector3

    @classmethod
    def of(cls, transform: Transform) -> FloatTransform:
        r = [float(v) for v in transform.rotation.reshape(-1)]
        t = [float(v) for v in transform.translation]
        return cls(tuple(r), tuple(t))   # type: ignore[arg-type]


def quaternion_matrix(qx: float, qy: float, qz: float, qw: float) -> Matrix3:
    """Rotation matrix of a unit quaternion (x, y, z, w)."""
    return (1 - 2 * (qy * qy + qz * qz), 2 * (qx * qy - qz * qw), 2 * (qx * qz + qy * qw),
            2 * (qx * qy + qz * qw), 1 - 2 * (qx * qx + qz * qz), 2 * (qy * qz - qx * qw),
            2 * (qx * qz - qy * qw), 2 * (qy * qz + qx * qw), 1 - 2 * (qx * qx + qy * qy))


def mat_mul(a: Matrix3, b: Matrix3) -> Matrix3:
    return (a[0] * b[0] + a[1] * b[3] + a[2] * b[6], a[0] * b[1] + a[1] * b[4] + a[2] * b[7],
            a[0] * b[2] + a[1] * b[5] + a[2] * b[8],
            a[3] * b[0] + a[4] * b[3] + a[5] * b[6], a[3] * b[1] + a[4] * b[4] + a[5] * b[7],
            a[3] * b[2] + a[4] * b[5] + a[5] * b[8],
            a[6] * b[0] + a[7] * b[3] + a[8] * b[6], a[6] * b[1] + a[7] * b[4] + a[8] * b[7],
            a[6] * b[2] + a[7] * b[5] + a[8] * b[8])


def mat_vec(a: Matrix3, v: Vector3) -> Vector3:
    return (a[0] * v[0] + a[1] * v[1] + a[2] * v[2], a[3] * v[0] + a[4] * v[1] + a[5] * v[2],
            a[6] * v[0] + a[7] * v[1] + a[8] * v[2])


class MeasuredPose(typing.NamedTuple):
    """A mocap pose in robot coordinates, with what the model cannot represent."""

    pose: Pose
    y_offset: float        # y of O_m in the base frame (m); the model has y_m = 0
    off_model_rad: float   # rotation left outside Ry(theta) Rz(psi) (rad)


class PoseConverter:
    """
    T_base_platform = T_base_mocap * T_mocap_body * T_body_platform, in floats.

    Projected on the robot's pose set; the same result as pose_input.platform_pose.
    """

    def __init__(self, mocap_to_base: Transform, body_to_platform: Transform,
                 quat_norm_tol: float = 1e-2) -> None:
        self.base = FloatTransform.of(mocap_to_base)
        self.body = FloatTransform.of(body_to_platform)
        self.quat_norm_tol = quat_norm_tol

    def convert(self, px: float, py: float, pz: float,
                qx: float, qy: float, qz: float, qw: float) -> MeasuredPose:
        """
        Convert a mocap pose (position, quaternion) to the robot's pose.

        Raises InputError for non-finite values or a quaternion whose norm is off 1.
        """
        if not all(map(math.isfinite, (px, py, pz, qx, qy, qz, qw))):
            raise InputError('pose has a NaN or infinite value')
        norm = math.sqrt(qx * qx + qy * qy + qz * qz + qw * qw)
        if abs(norm - 1.0) > self.quat_norm_tol:
            raise InputError(f'pose quaternion norm {norm:.4f} is not 1 '
                             f'(tolerance {self.quat_norm_tol})')
        body = quaternion_matrix(qx / norm, qy / norm, qz / norm, qw / norm)
        (rb, tb), (rp, tp) = self.base, self.body
        r_body = mat_mul(body, rp)
        offset = mat_vec(body, tp)
        t_mocap = (offset[0] + px, offset[1] + py, offset[2] + pz)
        r = mat_mul(rb, r_body)
        t = mat_vec(rb, t_mocap)
        tx, ty, tz = t[0] + tb[0], t[1] + tb[1], t[2] + tb[2]
        psi = math.atan2(r[3], r[4])
        theta = math.atan2(r[2], r[8])
        return MeasuredPose((tx, tz, theta, psi), ty, off_model_angle(r, theta, psi))


def robot_pose(values: typing.Sequence[float]) -> MeasuredPose:
    """
    Wrap a pose already in robot coordinates (x m, z m, theta rad, psi rad).

    InputError unless it is four finite numbers. It lies on the model by construction
    (y = 0, rotation Ry*Rz).
    """
    if len(values) != 4:
        raise InputError(f'a robot pose needs 4 values (x, z, theta, psi), got {len(values)}')
    x, z, theta, psi = (float(v) for v in values)
    if not all(map(math.isfinite, (x, z, theta, psi))):
        raise InputError('pose has a NaN or infinite value')
    return MeasuredPose((x, z, theta, psi), 0.0, 0.0)


def off_model_angle(r: Matrix3, theta: float, psi: float) -> float:
    """Rotation angle of Ry(theta) Rz(psi)^T r (rad): 0 when r is in the robot's set."""
    ct, st, cp, sp = math.cos(theta), math.sin(theta), math.cos(psi), math.sin(psi)
    m = (ct * cp, -ct * sp, st, sp, cp, 0.0, -st * cp, st * sp, ct)

    def rel(a: int, b: int) -> float:            # (m^T r)[a][b]
        return m[a] * r[b] + m[3 + a] * r[3 + b] + m[6 + a] * r[6 + b]

    trace = rel(0, 0) + rel(1, 1) + rel(2, 2)
    sx, sy, sz = rel(2, 1) - rel(1, 2), rel(0, 2) - rel(2, 0), rel(1, 0) - rel(0, 1)
    return math.atan2(math.sqrt(sx * sx + sy * sy + sz * sz), trace - 1.0)


class Tracked(typing.NamedTuple):
    pose: Pose
    residual_m: float      # max |q(pose) - q| after the iterations (m); inf when the step failed
    iterations: int
    legs: tuple | None     # leg_rows(pose): reusable for the indices of the tracked pose
    linear_step: Pose | None = None   # the first Newton step: A(start)^-1 dq, the first-order
    #                                   prediction of the pose change (None: no step was taken)


MAX_TRACK_STEP = 10.0
"""A Newton step larger than this (m or rad) is no step of a robot whose links are a metre long:
overflow or garbage, refused before it reaches a trigonometric function."""


def track(base: typing.Sequence, plat: typing.Sequence, start: Pose, q: typing.Sequence[float],
          iterations: int = 8, tol_m: float = 1e-11) -> Tracked:
    """
    Newton on q(X) = q from start: the forward-kinematics solution on start's branch.

    Warm-started from the last branch pose, one or two iterations suffice at sensor rates. The
    step A^-1 dq comes from the adjugate in closed form (no elimination loop).
    """
    x, z, th, ps = start
    first: Pose | None = None
    for k in range(iterations + 1):
        legs = leg_rows(math, base, plat, x, z, th, ps)
        qs = legs[1]
        d0, d1, d2, d3 = qs[0] - q[0], qs[1] - q[1], qs[2] - q[2], qs[3] - q[3]
        residual = max(abs(d0), abs(d1), abs(d2), abs(d3))
        if not math.isfinite(residual):
            return Tracked(start, math.inf, k, None)
        if residual < tol_m or k == iterations:
            return Tracked((x, z, th, ps), residual, k, legs, first)
        det, (c0, c1, c2, c3) = adjugate(legs[0])
        if not abs(det) > 1e-12:
            return Tracked((x, z, th, ps), residual, k, legs, first)
        f0, f1, f2, f3 = d0 / det, d1 / det, d2 / det, d3 / det
        step = (c0[0] * f0 + c1[0] * f1 + c2[0] * f2 + c3[0] * f3,
                c0[1] * f0 + c1[1] * f1 + c2[1] * f2 + c3[1] * f3,
                c0[2] * f0 + c1[2] * f1 + c2[2] * f2 + c3[2] * f3,
                c0[3] * f0 + c1[3] * f1 + c2[3] * f2 + c3[3] * f3)
        if not max(abs(v) for v in step) <= MAX_TRACK_STEP:     # also NaN
            return Tracked(start, math.inf, k, None, first)
        if first is None:
            first = (-step[0], -step[1], -step[2], -step[3])
        x, z, th, ps = x - step[0], z - step[1], th - step[2], ps - step[3]
    raise AssertionError('unreachable')
