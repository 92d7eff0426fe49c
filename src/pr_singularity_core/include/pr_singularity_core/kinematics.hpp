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
// Inverse kinematics, dq/dX (eq. 14) and its adjugate: shared by the indices and branch tracking.
#pragma once

#include <cmath>

#include "pr_singularity_core/geometry.hpp"

namespace pr_singularity_core
{

/// Rows of dq/dX (d q_i / d(x, z, theta, psi)) and the leg lengths q_i of one pose.
struct Legs
{
  Mat4 rows{};
  Row4 q{};
};

/// Legs of pose (x, z, theta, psi) with R = Ry(theta) Rz(psi) (closed_form.leg_rows).
inline Legs leg_rows(const Geometry & g, const Pose & pose)
{
  const double x = pose[0], z = pose[1], theta = pose[2], psi = pose[3];
  const double ct = std::cos(theta), st = std::sin(theta), cp = std::cos(psi), sp = std::sin(psi);
  Legs out;
  for (int i = 0; i < 4; ++i) {
    const double bx = g.base[i][0], by = g.base[i][1], bz = g.base[i][2];
    const double px = g.platform[i][0], py = g.platform[i][1], pz = g.platform[i][2];
    const double u = cp * px - sp * py;
    const double w = sp * px + cp * py;
    const double lx = x + ct * u + st * pz - bx;
    const double ly = w - by;
    const double lz = z - st * u + ct * pz - bz;
    const double q = std::sqrt(lx * lx + ly * ly + lz * lz);
    const double g_th = lx * (-st * u + ct * pz) + lz * (-ct * u - st * pz);
    const double du = -sp * px - cp * py, dw = cp * px - sp * py;
    const double g_ps = lx * ct * du + ly * dw - lz * st * du;
    out.rows[i] = {lx / q, lz / q, g_th / q, g_ps / q};
    out.q[i] = q;
  }
  return out;
}

/// Inverse kinematics q(X): the four actuator lengths (m).
inline Row4 inverse(const Geometry & g, const Pose & pose) {return leg_rows(g, pose).q;}

/// det(A) and the columns of adj(A) (column i = X_dot_i times det(A)), Laplace expansion in
/// 2x2 minors, in the reference's order of operations.
struct Adjugate
{
  double det{};
  Mat4 columns{};     // columns[i] = column i of adj(A)
};

inline Adjugate adjugate(const Mat4 & a)
{
  const double a00 = a[0][0], a01 = a[0][1], a02 = a[0][2], a03 = a[0][3];
  const double a10 = a[1][0], a11 = a[1][1], a12 = a[1][2], a13 = a[1][3];
  const double a20 = a[2][0], a21 = a[2][1], a22 = a[2][2], a23 = a[2][3];
  const double a30 = a[3][0], a31 = a[3][1], a32 = a[3][2], a33 = a[3][3];
  const double s0 = a00 * a11 - a10 * a01, s1 = a00 * a12 - a10 * a02, s2 = a00 * a13 - a10 * a03;
  const double s3 = a01 * a12 - a11 * a02, s4 = a01 * a13 - a11 * a03, s5 = a02 * a13 - a12 * a03;
  const double c5 = a22 * a33 - a32 * a23, c4 = a21 * a33 - a31 * a23, c3 = a21 * a32 - a31 * a22;
  const double c2 = a20 * a33 - a30 * a23, c1 = a20 * a32 - a30 * a22, c0 = a20 * a31 - a30 * a21;
  Adjugate out;
  out.det = s0 * c5 - s1 * c4 + s2 * c3 + s3 * c2 - s4 * c1 + s5 * c0;
  out.columns = {{
    {a11 * c5 - a12 * c4 + a13 * c3, -a10 * c5 + a12 * c2 - a13 * c1,
      a10 * c4 - a11 * c2 + a13 * c0, -a10 * c3 + a11 * c1 - a12 * c0},
    {-a01 * c5 + a02 * c4 - a03 * c3, a00 * c5 - a02 * c2 + a03 * c1,
      -a00 * c4 + a01 * c2 - a03 * c0, a00 * c3 - a01 * c1 + a02 * c0},
    {a31 * s5 - a32 * s4 + a33 * s3, -a30 * s5 + a32 * s2 - a33 * s1,
      a30 * s4 - a31 * s2 + a33 * s0, -a30 * s3 + a31 * s1 - a32 * s0},
    {-a21 * s5 + a22 * s4 - a23 * s3, a20 * s5 - a22 * s2 + a23 * s1,
      -a20 * s4 + a21 * s2 - a23 * s0, a20 * s3 - a21 * s1 + a22 * s0}}};
  return out;
}

}  // namespace pr_singularity_core
