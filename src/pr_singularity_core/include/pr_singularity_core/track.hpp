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
// Branch tracking: Newton on q(X) = q from the last branch pose (monitoring/floats.py track).
#pragma once

#include <cmath>

#include "pr_singularity_core/kinematics.hpp"

namespace pr_singularity_core
{

/// A Newton step larger than this (m or rad) is overflow or garbage: refused before it reaches
/// a trigonometric function.
constexpr double kMaxTrackStep = 10.0;

struct Tracked
{
  Pose pose{};              // the start pose when the step failed
  double residual_m{};      // max |q(pose) - q| (m); +inf when the step failed
  int iterations{};
  bool has_legs{};          // legs hold leg_rows(pose)
  Legs legs{};
  bool has_linear_step{};   // linear_step holds the first Newton step A(start)^-1 dq
  Pose linear_step{};
};

/// The forward-kinematics solution of q on start's branch; the step A^-1 dq comes from the
/// adjugate in closed form.
inline Tracked track(
  const Geometry & g, const Pose & start, const Row4 & q, int iterations = 8,
  double tol_m = 1e-11)
{
  Pose x = start;
  Tracked out;
  for (int k = 0; k <= iterations; ++k) {
    const Legs legs = leg_rows(g, x);
    const Row4 d{legs.q[0] - q[0], legs.q[1] - q[1], legs.q[2] - q[2], legs.q[3] - q[3]};
    const Row4 ad{std::fabs(d[0]), std::fabs(d[1]), std::fabs(d[2]), std::fabs(d[3])};
    const double residual = detail::py_max(ad.begin(), ad.end());
    out.iterations = k;
    if (!std::isfinite(residual)) {
      out.pose = start;
      out.residual_m = INFINITY;
      out.has_legs = false;
      out.has_linear_step = false;      // the reference drops the first step here
      return out;
    }
    if (residual < tol_m || k == iterations) {
      out.pose = x;
      out.residual_m = residual;
      out.has_legs = true;
      out.legs = legs;
      return out;
    }
    const Adjugate adj = adjugate(legs.rows);
    if (!(std::fabs(adj.det) > 1e-12)) {
      out.pose = x;
      out.residual_m = residual;
      out.has_legs = true;
      out.legs = legs;
      return out;
    }
    const double f0 = d[0] / adj.det, f1 = d[1] / adj.det, f2 = d[2] / adj.det;
    const double f3 = d[3] / adj.det;
    const Mat4 & c = adj.columns;
    Pose step;
    for (int r = 0; r < 4; ++r) {
      step[r] = c[0][r] * f0 + c[1][r] * f1 + c[2][r] * f2 + c[3][r] * f3;
    }
    const Row4 as{std::fabs(step[0]), std::fabs(step[1]), std::fabs(step[2]),
      std::fabs(step[3])};
    if (!(detail::py_max(as.begin(), as.end()) <= kMaxTrackStep)) {
      out.pose = start;
      out.residual_m = INFINITY;
      out.has_legs = false;
      return out;                       // keeps the first step, as the reference does
    }
    if (!out.has_linear_step) {
      out.has_linear_step = true;
      out.linear_step = {-step[0], -step[1], -step[2], -step[3]};
    }
    for (int r = 0; r < 4; ++r) {
      x[r] = x[r] - step[r];
    }
  }
  return out;   // not reached: k == iterations returns
}

}  // namespace pr_singularity_core
