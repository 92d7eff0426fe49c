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
// The robot builders' method written in C++ as a fair compiled baseline (bench only): per OTS,
// Newton-Raphson on their 5-equation system (three reciprocity equations with the locked
// actuators' TWS, |w| = 1 and the RPU constraint cos(theta) w_x = sin(theta) w_z), tolerance
// max |F| < 1e-7, at most 30 iterations, warm-started from the previous sample; det_jd by the
// same closed form as the indices, Omega from acos of the axis dots (bench/baseline.py
// FloatNewton).
#pragma once

#include <algorithm>
#include <cmath>
#include <utility>

#include "pr_singularity_core/kinematics.hpp"

namespace pr_singularity_core
{

struct NewtonResult
{
  double det_jd{};
  std::array<double, 6> omega_deg{};
  std::array<std::array<double, 5>, 4> ots{};   // (wx, wy, wz, vx, vz) per actuator
  int iterations{};                             // summed over the four screws
};

class NewtonBaseline
{
public:
  explicit NewtonBaseline(const Geometry & g, double tol = 1e-7, int max_iter = 30)
  : g_(g), tol_(tol), max_iter_(max_iter) {}

  void reset() {warm_ = false;}

  NewtonResult indices(const Pose & pose)
  {
    const double x = pose[0], z = pose[1], theta = pose[2], psi = pose[3];
    const double ct = std::cos(theta), st = std::sin(theta), cp = std::cos(psi), sp = std::sin(psi);
    std::array<std::array<double, 6>, 4> tws;
    for (int i = 0; i < 4; ++i) {
      const double bx = g_.base[i][0], by = g_.base[i][1], bz = g_.base[i][2];
      const double px = g_.platform[i][0], py = g_.platform[i][1], pz = g_.platform[i][2];
      const double rx = ct * (cp * px - sp * py) + st * pz, ry = sp * px + cp * py;
      const double rz = -st * (cp * px - sp * py) + ct * pz;
      const double lx = x + rx - bx, ly = ry - by, lz = z + rz - bz;
      const double n = std::sqrt(lx * lx + ly * ly + lz * lz);
      const double fx = lx / n, fy = ly / n, fz = lz / n;
      tws[i] = {fx, fy, fz, ry * fz - rz * fy, rz * fx - rx * fz, rx * fy - ry * fx};
    }
    NewtonResult out;
    for (int i = 0; i < 4; ++i) {
      double lin[3][5];
      int r = 0;
      for (int j = 0; j < 4; ++j) {
        if (j == i) {continue;}
        const auto & t = tws[j];
        const double row[5] = {t[3], t[4], t[5], t[0], t[2]};
        std::copy(row, row + 5, lin[r++]);
      }
      std::array<double, 5> u = warm_ ? prev_[i] : std::array<double, 5>{0.0, 1.0, 0.0, 0.0, 0.0};
      for (int k = 0; k < max_iter_; ++k) {
        double f[5];
        for (int e = 0; e < 3; ++e) {
          f[e] = lin[e][0] * u[0] + lin[e][1] * u[1] + lin[e][2] * u[2] + lin[e][3] * u[3] +
            lin[e][4] * u[4];
        }
        f[3] = u[0] * u[0] + u[1] * u[1] + u[2] * u[2] - 1.0;
        f[4] = ct * u[0] - st * u[2];
        double worst = 0.0;
        for (double v : f) {worst = std::max(worst, std::fabs(v));}
        if (worst < tol_) {break;}
        double m[5][6];
        for (int e = 0; e < 3; ++e) {
          for (int c = 0; c < 5; ++c) {m[e][c] = lin[e][c];}
        }
        const double r3[5] = {2 * u[0], 2 * u[1], 2 * u[2], 0.0, 0.0};
        const double r4[5] = {ct, 0.0, -st, 0.0, 0.0};
        for (int c = 0; c < 5; ++c) {m[3][c] = r3[c]; m[4][c] = r4[c];}
        for (int e = 0; e < 5; ++e) {m[e][5] = f[e];}
        double step[5];
        if (!solve5(m, step)) {break;}
        for (int c = 0; c < 5; ++c) {u[c] -= step[c];}
        ++out.iterations;
      }
      out.ots[i] = u;
    }
    prev_ = out.ots;
    warm_ = true;
    out.det_jd = adjugate(leg_rows(g_, pose).rows).det;
    for (int p = 0; p < 6; ++p) {
      const auto & wi = out.ots[kPairs[p][0]];
      const auto & wj = out.ots[kPairs[p][1]];
      const double ni = std::sqrt(wi[0] * wi[0] + wi[1] * wi[1] + wi[2] * wi[2]);
      const double nj = std::sqrt(wj[0] * wj[0] + wj[1] * wj[1] + wj[2] * wj[2]);
      const double dot = std::fabs(wi[0] * wj[0] + wi[1] * wj[1] + wi[2] * wj[2]) / (ni * nj);
      out.omega_deg[p] = std::acos(std::min(1.0, dot)) * kRadToDeg;
    }
    return out;
  }

private:
  /// Gaussian elimination with partial pivoting on the augmented 5x6 matrix.
  static bool solve5(double (& m)[5][6], double (& x)[5])
  {
    constexpr int n = 5;
    for (int col = 0; col < n; ++col) {
      int piv = col;
      for (int r = col + 1; r < n; ++r) {
        if (std::fabs(m[r][col]) > std::fabs(m[piv][col])) {piv = r;}
      }
      if (std::fabs(m[piv][col]) < 1e-14) {return false;}
      if (piv != col) {std::swap(m[col], m[piv]);}
      for (int r = col + 1; r < n; ++r) {
        const double f = m[r][col] / m[col][col];
        if (f != 0.0) {
          for (int c = col; c <= n; ++c) {m[r][c] -= f * m[col][c];}
        }
      }
    }
    for (int r = n - 1; r >= 0; --r) {
      double s = m[r][n];
      for (int c = r + 1; c < n; ++c) {s -= m[r][c] * x[c];}
      x[r] = s / m[r][r];
    }
    return true;
  }

  Geometry g_;
  double tol_;
  int max_iter_;
  bool warm_{false};
  std::array<std::array<double, 5>, 4> prev_{};
};

}  // namespace pr_singularity_core
