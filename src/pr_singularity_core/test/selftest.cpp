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
// Self-test of pr_singularity_core, independent of the Python reference: algebraic identities
// (A adj(A) = det I), finite differences (dq/dX, d det / dX), round trips (IK -> tracking,
// quaternion -> angles) and the builders' Newton against the closed form. Exit 0 when all hold.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <vector>

#include "pr_singularity_core/pr_singularity_core.hpp"

namespace psc = pr_singularity_core;

namespace
{

int failures = 0;
int checks = 0;

void check(bool ok, const char * what, double value = 0.0)
{
  ++checks;
  if (!ok) {
    ++failures;
    std::printf("FAIL %s (%.6g)\n", what, value);
  }
}

/// A deterministic pseudo-random pose inside the workspace of Table 1.
psc::Pose pose_of(unsigned k)
{
  auto u = [&](unsigned salt) {
      unsigned h = (k + 1) * 2654435761u ^ (salt * 40503u);
      h ^= h >> 13; h *= 0x5bd1e995u; h ^= h >> 15;
      return (h & 0xFFFFFF) / static_cast<double>(0xFFFFFF);
    };
  return {-0.2 + 0.45 * u(1), 0.6 + 0.25 * u(2), -0.5 + 1.0 * u(3), -0.5 + 1.2 * u(4)};
}

void check_geometry(const psc::Geometry & g, const char * name)
{
  char what[160];
  for (unsigned k = 0; k < 200; ++k) {
    const psc::Pose x = pose_of(k);
    const psc::Legs legs = psc::leg_rows(g, x);
    const psc::Adjugate adj = psc::adjugate(legs.rows);
    // A adj(A) = det I
    double worst = 0.0;
    for (int r = 0; r < 4; ++r) {
      for (int c = 0; c < 4; ++c) {
        double s = 0.0;
        for (int m = 0; m < 4; ++m) {
          s += legs.rows[r][m] * adj.columns[c][m];
        }
        worst = std::fmax(worst, std::fabs(s - (r == c ? adj.det : 0.0)));
      }
    }
    std::snprintf(what, sizeof(what), "%s: A adj(A) = det I", name);
    check(worst < 1e-12, what, worst);
    // rows of dq/dX against central differences of the inverse kinematics
    const double h = 1e-6;
    worst = 0.0;
    for (int k2 = 0; k2 < 4; ++k2) {
      psc::Pose a = x, b = x;
      a[k2] += h;
      b[k2] -= h;
      const psc::Row4 qa = psc::inverse(g, a), qb = psc::inverse(g, b);
      for (int i = 0; i < 4; ++i) {
        worst = std::fmax(worst, std::fabs((qa[i] - qb[i]) / (2 * h) - legs.rows[i][k2]));
      }
    }
    std::snprintf(what, sizeof(what), "%s: dq/dX = finite differences", name);
    check(worst < 1e-7, what, worst);
    // tracking recovers the pose from its own leg lengths, from a start 5 mm / 0.5 deg away
    psc::Pose start = x;
    start[0] += 5e-3;
    start[2] += 0.0087;
    const psc::Tracked t = psc::track(g, start, legs.q, 20);
    double off = 0.0;
    for (int i = 0; i < 4; ++i) {
      off = std::fmax(off, std::fabs(t.pose[i] - x[i]));
    }
    if (std::fabs(adj.det) > 1e-3) {
      std::snprintf(what, sizeof(what), "%s: track(inverse(x)) = x", name);
      check(t.residual_m < 1e-10 && off < 1e-8, what, off);
      check(t.has_linear_step, "first-order step reported");
    }
    // the indices: Omega in [0, 90], dominant pair is the smallest, det_jd_raw = 16 det prod q
    const psc::Indices ind = psc::indices(g, x);
    double lowest = 90.0;
    for (double o : ind.omega_deg) {
      check(o >= 0.0 && o <= 90.0, "Omega in [0, 90] deg", o);
      lowest = std::fmin(lowest, o);
    }
    check(ind.omega_min_deg == lowest, "omega_min is the smallest Omega", ind.omega_min_deg);
    const double raw = 16.0 * ind.det_jd * ind.q[0] * ind.q[1] * ind.q[2] * ind.q[3];
    check(std::fabs(raw - ind.det_jd_raw) <= 1e-12 * std::fabs(raw), "det_jd_raw", raw);
    // escape_q: a small actuator move along it raises the binding relative index
    const double lim_det = 0.015, lim_om = 1.8;
    const psc::Escape e = psc::escape(g, x, lim_det, lim_om, ind);
    if (std::isfinite(e.escape_q[0]) && std::fabs(adj.det) > 1e-2) {
      psc::Row4 q = ind.q;
      for (int i = 0; i < 4; ++i) {
        q[i] += 1e-6 * e.escape_q[i];
      }
      const psc::Tracked moved = psc::track(g, x, q, 20);
      const psc::Indices after = psc::indices(g, moved.pose);
      const double r0 = std::fmin(std::fabs(ind.det_jd) / lim_det, ind.omega_min_deg / lim_om);
      const double r1 = std::fmin(std::fabs(after.det_jd) / lim_det,
          after.omega_min_deg / lim_om);
      std::snprintf(what, sizeof(what), "%s: escape_q raises r", name);
      check(r1 > r0, what, r1 - r0);
    }
  }
}

}  // namespace

int main()
{
  const psc::Geometry table1 = psc::Geometry::table1();
  const double deg = 3.14159265358979323846 / 180.0;
  check_geometry(table1, "table1");
  check_geometry(psc::Geometry::from_parameters(0.4, 0.4, 0.4, 90 * deg, 45 * deg, 0.0, 0.3,
    0.3, 0.3, 50 * deg, 90 * deg), "ds=0");
  check_geometry(psc::Geometry::from_parameters(0.45, 0.38, 0.42, 80 * deg, 50 * deg, 0.2,
    0.28, 0.32, 0.3, 55 * deg, 85 * deg), "other build");

  // the builders' 11-vector order (R1 R2 R3 ds beta_FB beta_FC Rm1 Rm2 Rm3 beta_MB beta_MC)
  const psc::Geometry from_vector = psc::Geometry::from_config_params(
    {0.4, 0.4, 0.4, 0.15, 90 * deg, 45 * deg, 0.3, 0.3, 0.3, 50 * deg, 90 * deg});
  for (int i = 0; i < 4; ++i) {
    for (int k = 0; k < 3; ++k) {
      check(from_vector.base[i][k] == table1.base[i][k] &&
        from_vector.platform[i][k] == table1.platform[i][k], "config params order");
    }
  }

  // the builders' Newton converges to the same screws as the closed form (1e-7 tolerance)
  psc::NewtonBaseline newton(table1);
  double worst = 0.0;
  for (unsigned k = 0; k < 300; ++k) {
    const double s = k / 300.0;
    const psc::Pose x{0.05 * std::sin(6.28 * s), 0.7 + 0.05 * s, 0.3 * std::sin(3.14 * s),
      0.4 * s};
    const psc::NewtonResult r = newton.indices(x);
    const psc::Indices ind = psc::indices(table1, x);
    check(r.det_jd == ind.det_jd, "Newton baseline det from the same closed form", r.det_jd);
    for (int p = 0; p < 6; ++p) {
      worst = std::fmax(worst, std::fabs(r.omega_deg[p] - ind.omega_deg[p]));
    }
  }
  check(worst < 1e-3, "Newton baseline Omega = closed form", worst);

  // pose conversion: the quaternion of Ry(theta) Rz(psi) gives theta, psi and no off-model angle
  const psc::PoseConverter conv(psc::Transform{}, psc::Transform{});
  const double th = 0.3, ps = -0.4;
  const double qx = std::sin(th / 2) * std::sin(ps / 2), qy = std::sin(th / 2) * std::cos(ps / 2);
  const double qz = std::cos(th / 2) * std::sin(ps / 2), qw = std::cos(th / 2) * std::cos(ps / 2);
  const psc::MeasuredPose m = conv.convert(0.01, 0.002, 0.7, qx, qy, qz, qw);
  check(m.error == psc::PoseError::kNone, "convert accepts a unit quaternion");
  check(std::fabs(m.pose[2] - th) < 1e-12 && std::fabs(m.pose[3] - ps) < 1e-12,
    "convert angles", m.pose[2] - th);
  check(std::fabs(m.y_offset - 0.002) < 1e-15 && m.off_model_rad < 1e-7, "convert y, off model",
    m.off_model_rad);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  check(conv.convert(nan, 0, 0.7, 0, 0, 0, 1).error == psc::PoseError::kNotFinite, "NaN pose");
  check(conv.convert(0, 0, 0.7, 0, 0, 0, 1.5).error == psc::PoseError::kQuaternionNorm,
    "quaternion norm");
  // NaN and overflow never give a finite tracked pose
  const psc::Tracked bad = psc::track(table1, {0.0, 0.7, 0.0, 0.0}, {nan, 0.7, 0.7, 0.7});
  check(!(bad.residual_m < 1.0), "NaN lengths are not tracked", bad.residual_m);
  const psc::Tracked huge = psc::track(table1, {0.0, 0.7, 0.0, 0.0}, {1e300, 1e300, 0.7, 0.7});
  check(std::isinf(huge.residual_m), "absurd lengths are refused", huge.residual_m);

  // approach: r falling linearly at 1 per second reaches 1 in (r - 1) s
  psc::Approach approach(0.2);
  psc::ApproachResult res{};
  for (int k = 0; k <= 50; ++k) {
    res = approach.update(k * 1e-3, 2.0 - k * 1e-3, 5.0, false);
  }
  check(std::fabs(res.time_to_limit_s - (1.0 - 0.05)) < 1e-6, "time to limit",
    res.time_to_limit_s);
  check(res.speed_scale == 1.0, "speed scale 1 above the warn band", res.speed_scale);
  check(approach.update(1.0, nan, 5.0, false).speed_scale == 0.0, "NaN index: scale 0");

  // forward kinematics' polish: seeds near a pose come back to it; a NaN seed stays NaN
  const psc::Pose exact{0.03, 0.72, 0.2, -0.1};
  const psc::Row4 q_exact = psc::inverse(table1, exact);
  std::vector<psc::Pose> seeds{{0.04, 0.71, 0.22, -0.08}, {0.02, 0.73, 0.18, -0.12},
    {nan, 0.7, 0.0, 0.0}};
  std::vector<double> residual;
  psc::polish(table1, seeds, q_exact, 8, residual);
  for (int k = 0; k < 2; ++k) {
    double off = 0.0;
    for (int r = 0; r < 4; ++r) {
      off = std::max(off, std::fabs(seeds[k][r] - exact[r]));
    }
    check(residual[k] < 1e-13 && off < 1e-10, "polish converges to the pose", off);
  }
  check(std::isnan(residual[2]), "polish: a NaN seed has a NaN residual", residual[2]);

  std::printf("%s: %d checks, %d failures\n", failures ? "FAILED" : "ok", checks, failures);
  return failures ? 1 : 0;
}
