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
// Forward kinematics, last step: Newton on q(X) = q for every candidate pose of the resultant,
// in lockstep, as kinematics/forward.py _polish does with numpy arrays (same steps, same stop).
#pragma once

#include <cmath>
#include <vector>

#include "pr_singularity_core/kinematics.hpp"

namespace pr_singularity_core
{

/// |det(dq/dX)| at or below this gives a zero step for that candidate (forward.py).
constexpr double kPolishSingularDet = 1e-14;
/// Every candidate below this residual (m), or not finite: the lockstep loop stops.
constexpr double kPolishDoneResidual = 1e-13;

namespace detail
{

/// max |a_i| with NaN propagating, as numpy's max over an axis.
inline double nan_max_abs(const Row4 & a)
{
  double m = std::fabs(a[0]);
  for (int i = 1; i < 4; ++i) {
    const double v = std::fabs(a[i]);
    if (std::isnan(v) || std::isnan(m)) {
      m = NAN;
    } else if (v > m) {
      m = v;
    }
  }
  return m;
}

}  // namespace detail

/// Polish candidates in place (up to `iterations` steps each, all together); residual[k] is
/// max |q(candidate k) - q| (m) at the returned pose, NaN or inf when it diverged.
inline void polish(
  const Geometry & g, std::vector<Pose> & x, const Row4 & q, int iterations,
  std::vector<double> & residual)
{
  const std::size_t n = x.size();
  residual.assign(n, NAN);
  std::vector<Legs> legs(n);
  std::vector<Row4> dq(n);
  for (int it = 0; it <= iterations; ++it) {
    bool done = true;
    for (std::size_t k = 0; k < n; ++k) {
      legs[k] = leg_rows(g, x[k]);
      for (int i = 0; i < 4; ++i) {
        dq[k][i] = legs[k].q[i] - q[i];
      }
      residual[k] = detail::nan_max_abs(dq[k]);
      done = done && (!std::isfinite(residual[k]) || residual[k] < kPolishDoneResidual);
    }
    if (it == iterations || done) {
      return;
    }
    for (std::size_t k = 0; k < n; ++k) {
      const Adjugate adj = adjugate(legs[k].rows);
      const double inv = std::fabs(adj.det) > kPolishSingularDet ? 1.0 / adj.det : 0.0;
      const double f0 = inv * dq[k][0], f1 = inv * dq[k][1], f2 = inv * dq[k][2];
      const double f3 = inv * dq[k][3];
      const Mat4 & c = adj.columns;
      for (int r = 0; r < 4; ++r) {
        const double step = c[0][r] * f0 + c[1][r] * f1 + c[2][r] * f2 + c[3][r] * f3;
        x[k][r] = x[k][r] - (std::isfinite(step) ? step : 0.0);
      }
    }
  }
}

}  // namespace pr_singularity_core
