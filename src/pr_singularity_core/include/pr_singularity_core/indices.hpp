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
// The singularity indices of one pose in closed form (paper secs. 2.3-3.6): det_jd, det_jd_raw,
// the six Omega_ij between Output Twist Screws, the dominant pair and its linear gap.
#pragma once

#include <cmath>

#include "pr_singularity_core/kinematics.hpp"

namespace pr_singularity_core
{

struct Indices
{
  Row4 q{};                               // leg lengths (m)
  double det_jd{};                        // det(dq/dX), signed
  double det_jd_raw{};                    // det(J_D) of eq. (16) = 16 det_jd q1 q2 q3 q4
  std::array<double, 6> omega_deg{};      // Omega_ij (deg), kPairs order
  std::array<double, 6> dots{};           // w_i . w_j
  std::array<int, 2> dominant_pair{};     // 1-based limbs of the smallest Omega
  double omega_min_deg{};
  double linear_gap{};                    // |v_i - s v_j| of the dominant pair (m/rad)
  std::array<Vec3, 4> w{};                // unit OTS axes (NaN: no screw axis)
  std::array<std::array<double, 2>, 4> v{};   // their linear parts (vx, vz) at O_m
  Mat4 x_dots{};                          // columns of adj(dq/dX): det_jd * X_dot_i
};

/// Indices from the legs of the pose (leg_rows of this very pose).
inline Indices indices_from_legs(const Legs & legs, double theta)
{
  const double ct = std::cos(theta), st = std::sin(theta);
  const Adjugate adj = adjugate(legs.rows);
  Indices out;
  out.q = legs.q;
  out.det_jd = adj.det;
  out.det_jd_raw = 16.0 * adj.det * legs.q[0] * legs.q[1] * legs.q[2] * legs.q[3];
  out.x_dots = adj.columns;
  for (int i = 0; i < 4; ++i) {
    const double xd = adj.columns[i][0], zd = adj.columns[i][1];
    const double thd = adj.columns[i][2], psd = adj.columns[i][3];
    const double n = std::sqrt(thd * thd + psd * psd);
    const double scale = std::sqrt(xd * xd + zd * zd + thd * thd + psd * psd);
    const double inv = n <= 1e-12 * scale ? NAN : 1.0 / n;
    out.w[i] = {st * psd * inv, thd * inv, ct * psd * inv};
    out.v[i] = {xd * inv, zd * inv};
  }
  for (int p = 0; p < 6; ++p) {
    const Vec3 & a = out.w[kPairs[p][0]];
    const Vec3 & b = out.w[kPairs[p][1]];
    const double dot = a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    const double cx = a[1] * b[2] - a[2] * b[1], cy = a[2] * b[0] - a[0] * b[2];
    const double cz = a[0] * b[1] - a[1] * b[0];
    out.omega_deg[p] = std::atan2(std::sqrt(cx * cx + cy * cy + cz * cz), std::fabs(dot)) *
      kRadToDeg;
    out.dots[p] = dot;
  }
  const int best = detail::dominant(out.omega_deg);
  const int i = kPairs[best][0], j = kPairs[best][1];
  const double s = out.dots[best] < 0 ? -1.0 : 1.0;
  out.dominant_pair = {i + 1, j + 1};
  out.omega_min_deg = out.omega_deg[best];
  out.linear_gap = std::hypot(out.v[i][0] - s * out.v[j][0], out.v[i][1] - s * out.v[j][1]);
  return out;
}

/// Indices of pose (x, z, theta, psi).
inline Indices indices(const Geometry & g, const Pose & pose)
{
  return indices_from_legs(leg_rows(g, pose), pose[2]);
}

}  // namespace pr_singularity_core
