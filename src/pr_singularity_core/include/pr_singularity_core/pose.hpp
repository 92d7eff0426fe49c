// Copyright 2026 pr-singularity-monitor maintainers
//
// Licensed under the Apache License, Version 2.0 (the "License");
// you may not use this file except in compliance with the License.
// You may obtain a copy of the License at
//
//     http://www.apache.org/licenses/LICENSE-2.0
//
// Unless required by applicable law or agreed to in writing, software
// distributed under the License is distributed on an "AS IS" BASIS,
// WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
// See the License for the specific language governing permissions and
// limitations under the License.
//
// Mocap pose -> robot pose (monitoring/floats.py PoseConverter): T_base_platform =
// T_base_mocap * T_mocap_body * T_body_platform, projected on the robot's set Ry(theta) Rz(psi),
// with what the model cannot represent (y offset, off-model rotation angle).
#pragma once

#include <cmath>

#include "pr_singularity_core/geometry.hpp"

namespace pr_singularity_core
{

using Mat3 = std::array<double, 9>;     // row-major

struct Transform
{
  Mat3 rotation{1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0};
  Vec3 translation{};
};

enum class PoseError { kNone = 0, kNotFinite = 1, kQuaternionNorm = 2 };

struct MeasuredPose
{
  PoseError error{PoseError::kNone};
  double quaternion_norm{};     // of the input (reported with kQuaternionNorm)
  Pose pose{};
  double y_offset{};            // y of O_m in the base frame (m); the model has y = 0
  double off_model_rad{};       // rotation left outside Ry(theta) Rz(psi)
};

namespace detail
{

inline Mat3 quaternion_matrix(double qx, double qy, double qz, double qw)
{
  return {1 - 2 * (qy * qy + qz * qz), 2 * (qx * qy - qz * qw), 2 * (qx * qz + qy * qw),
    2 * (qx * qy + qz * qw), 1 - 2 * (qx * qx + qz * qz), 2 * (qy * qz - qx * qw),
    2 * (qx * qz - qy * qw), 2 * (qy * qz + qx * qw), 1 - 2 * (qx * qx + qy * qy)};
}

inline Mat3 mat_mul(const Mat3 & a, const Mat3 & b)
{
  Mat3 out;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) {
      out[3 * r + c] = a[3 * r] * b[c] + a[3 * r + 1] * b[3 + c] + a[3 * r + 2] * b[6 + c];
    }
  }
  return out;
}

inline Vec3 mat_vec3(const Mat3 & a, const Vec3 & v)
{
  return {a[0] * v[0] + a[1] * v[1] + a[2] * v[2], a[3] * v[0] + a[4] * v[1] + a[5] * v[2],
    a[6] * v[0] + a[7] * v[1] + a[8] * v[2]};
}

}  // namespace detail

/// Rotation angle of (Ry(theta) Rz(psi))^T r (rad): 0 when r is in the robot's set.
inline double off_model_angle(const Mat3 & r, double theta, double psi)
{
  const double ct = std::cos(theta), st = std::sin(theta), cp = std::cos(psi), sp = std::sin(psi);
  const Mat3 m{ct * cp, -ct * sp, st, sp, cp, 0.0, -st * cp, st * sp, ct};
  auto rel = [&](int a, int b) {
      return m[a] * r[b] + m[3 + a] * r[3 + b] + m[6 + a] * r[6 + b];
    };
  const double trace = rel(0, 0) + rel(1, 1) + rel(2, 2);
  const double sx = rel(2, 1) - rel(1, 2), sy = rel(0, 2) - rel(2, 0), sz = rel(1, 0) - rel(0, 1);
  return std::atan2(std::sqrt(sx * sx + sy * sy + sz * sz), trace - 1.0);
}

class PoseConverter
{
public:
  PoseConverter(
    const Transform & mocap_to_base, const Transform & body_to_platform,
    double quat_norm_tol = 1e-2)
  : base_(mocap_to_base), body_(body_to_platform), quat_norm_tol_(quat_norm_tol) {}

  double quat_norm_tol() const {return quat_norm_tol_;}

  /// Position (m) and quaternion (x, y, z, w) of the mocap body; error set for non-finite
  /// values or a quaternion whose norm is off 1 by more than the tolerance.
  MeasuredPose convert(
    double px, double py, double pz, double qx, double qy, double qz, double qw) const
  {
    MeasuredPose out;
    const double v[7] = {px, py, pz, qx, qy, qz, qw};
    for (double value : v) {
      if (!std::isfinite(value)) {out.error = PoseError::kNotFinite; return out;}
    }
    const double norm = std::sqrt(qx * qx + qy * qy + qz * qz + qw * qw);
    out.quaternion_norm = norm;
    if (std::fabs(norm - 1.0) > quat_norm_tol_) {
      out.error = PoseError::kQuaternionNorm;
      return out;
    }
    const Mat3 body = detail::quaternion_matrix(qx / norm, qy / norm, qz / norm, qw / norm);
    const Mat3 r_body = detail::mat_mul(body, body_.rotation);
    const Vec3 offset = detail::mat_vec3(body, body_.translation);
    const Vec3 t_mocap{offset[0] + px, offset[1] + py, offset[2] + pz};
    const Mat3 r = detail::mat_mul(base_.rotation, r_body);
    const Vec3 t = detail::mat_vec3(base_.rotation, t_mocap);
    const double tx = t[0] + base_.translation[0], ty = t[1] + base_.translation[1];
    const double tz = t[2] + base_.translation[2];
    const double psi = std::atan2(r[3], r[4]);
    const double theta = std::atan2(r[2], r[8]);
    out.pose = {tx, tz, theta, psi};
    out.y_offset = ty;
    out.off_model_rad = off_model_angle(r, theta, psi);
    return out;
  }

private:
  Transform base_;
  Transform body_;
  double quat_norm_tol_;
};

}  // namespace pr_singularity_core
