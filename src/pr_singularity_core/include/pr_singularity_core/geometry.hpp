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
// Geometry of one 3UPS+RPU build: the attachment points of the four limbs.
//
// Base points A0, B0, C0, D0 in the base frame O_f and platform points A1, B1, C1, O_m in the
// mobile frame (metres), as Geometry.base_points / platform_points of the Python package.
// Any build is accepted (ds = 0 included): the closed form only needs the points.
#pragma once

#include <array>
#include <cmath>

namespace pr_singularity_core
{

using Vec3 = std::array<double, 3>;
using Pose = std::array<double, 4>;     // x_m (m), z_m (m), theta (rad), psi (rad)
using Row4 = std::array<double, 4>;
using Mat4 = std::array<Row4, 4>;       // row-major 4x4

/// Limb pairs (0-based) of the six Omega_ij: 12, 13, 14, 23, 24, 34.
constexpr std::array<std::array<int, 2>, 6> kPairs{{{0, 1}, {0, 2}, {0, 3}, {1, 2}, {1, 3},
  {2, 3}}};

/// 180 / pi as CPython's math.degrees multiplies by it.
constexpr double kRadToDeg = 180.0 / 3.14159265358979323846;

struct Geometry
{
  std::array<Vec3, 4> base{};       // A0, B0, C0, D0 in O_f (m)
  std::array<Vec3, 4> platform{};   // A1, B1, C1, O_m in the mobile frame (m)

  /// The points of the paper's Table 1 parametrisation (lengths in m, angles in rad).
  static Geometry from_parameters(
    double r1, double r2, double r3, double beta_fb, double beta_fc, double ds,
    double rm1, double rm2, double rm3, double beta_mb, double beta_mc)
  {
    Geometry g;
    g.base = {{{-r1, 0.0, 0.0},
      {r2 * std::cos(beta_fb), r2 * std::sin(beta_fb), 0.0},
      {r3 * std::cos(beta_fc), -r3 * std::sin(beta_fc), 0.0},
      {ds, 0.0, 0.0}}};
    g.platform = {{{-rm1, 0.0, 0.0},
      {rm2 * std::cos(beta_mb), rm2 * std::sin(beta_mb), 0.0},
      {rm3 * std::cos(beta_mc), -rm3 * std::sin(beta_mc), 0.0},
      {0.0, 0.0, 0.0}}};
    return g;
  }

  /// From the builders' robot_config_params 11-vector, in their order R1 R2 R3 ds beta_FB
  /// beta_FC Rm1 Rm2 Rm3 beta_MB beta_MC (m, rad), as their nodes take it as a parameter.
  static Geometry from_config_params(const std::array<double, 11> & v)
  {
    return from_parameters(v[0], v[1], v[2], v[4], v[5], v[3], v[6], v[7], v[8], v[9], v[10]);
  }

  /// Table 1 of the paper (the shipped geometry.yaml).
  static Geometry table1()
  {
    const double deg = 3.14159265358979323846 / 180.0;
    return from_parameters(0.4, 0.4, 0.4, 90.0 * deg, 45.0 * deg, 0.15, 0.3, 0.3, 0.3,
             50.0 * deg, 90.0 * deg);
  }
};

namespace detail
{

/// Python's max(a, b, ...) of floats: the first item stays unless a later one is greater
/// (so a NaN first wins and a NaN later is skipped, exactly as the reference does).
template<typename It>
inline double py_max(It first, It last)
{
  double out = *first;
  for (++first; first != last; ++first) {
    if (*first > out) {out = *first;}
  }
  return out;
}

/// Python's min(a, b) of two floats.
inline double py_min2(double a, double b) {return b < a ? b : a;}

/// Index of the smallest Omega, NaN counted as +inf, the first of equals (the reference's
/// min(range(6), key=...)).
inline int dominant(const std::array<double, 6> & omega)
{
  auto key = [&](int p) {return std::isnan(omega[p]) ? INFINITY : omega[p];};
  int best = 0;
  double best_key = key(0);
  for (int p = 1; p < 6; ++p) {
    const double k = key(p);
    if (k < best_key) {best = p; best_key = k;}
  }
  return best;
}

}  // namespace detail

}  // namespace pr_singularity_core
