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
// The direction out of a singularity in actuator space (kinematics/gradients.py): the
// closed-form gradient of the binding relative index r = min(|det_jd| / det_jd_limit,
// Omega_min / omega_limit_deg), mapped to dq by A^-1 = adj(A) / det(A) and normalised.
#pragma once

#include <cmath>

#include "pr_singularity_core/indices.hpp"

namespace pr_singularity_core
{

/// |det(dq/dX)| below which dX/dq does not exist: escape_q is NaN.
constexpr double kSingularDet = 1e-9;

struct Escape
{
  bool binding_det{};       // true: det_jd binds, false: Omega
  double ratio{};           // r of the binding index
  Row4 dr_dx{NAN, NAN, NAN, NAN};
  Row4 escape_q{NAN, NAN, NAN, NAN};   // unit dr/dq; NaN where dq/dX is singular
};

namespace detail
{

struct LegHessians
{
  Mat4 rows{};
  std::array<std::array<double, 16>, 4> hess{};   // row-major Hessian of each q_i over X
};

inline LegHessians leg_hessians(const Geometry & g, const Pose & pose)
{
  const double x = pose[0], z = pose[1], theta = pose[2], psi = pose[3];
  const double ct = std::cos(theta), st = std::sin(theta), cp = std::cos(psi), sp = std::sin(psi);
  LegHessians out;
  for (int i = 0; i < 4; ++i) {
    const double bx = g.base[i][0], by = g.base[i][1], bz = g.base[i][2];
    const double px = g.platform[i][0], py = g.platform[i][1], pz = g.platform[i][2];
    const double u = cp * px - sp * py;
    const double w = sp * px + cp * py;
    const double lx = x + ct * u + st * pz - bx, ly = w - by, lz = z - st * u + ct * pz - bz;
    const double tx = -st * u + ct * pz, tz = -ct * u - st * pz;
    const double qx = -ct * w, qy = u, qz = st * w;
    const double q = std::sqrt(lx * lx + ly * ly + lz * lz);
    const double iq = 1.0 / q;
    const double a0 = lx * iq, a1 = lz * iq, a2 = (lx * tx + lz * tz) * iq;
    const double a3 = (lx * qx + ly * qy + lz * qz) * iq;
    const double s_tt = lx * (-ct * u - st * pz) + lz * (st * u - ct * pz);
    const double s_tp = lx * st * w + lz * ct * w;
    const double s_pp = lx * (-ct * u) - ly * w + lz * st * u;
    const double h01 = -a0 * a1 * iq, h02 = (tx - a0 * a2) * iq, h03 = (qx - a0 * a3) * iq;
    const double h12 = (tz - a1 * a2) * iq, h13 = (qz - a1 * a3) * iq;
    const double h23 = (tx * qx + tz * qz + s_tp - a2 * a3) * iq;
    out.hess[i] = {(1.0 - a0 * a0) * iq, h01, h02, h03,
      h01, (1.0 - a1 * a1) * iq, h12, h13,
      h02, h12, (tx * tx + tz * tz + s_tt - a2 * a2) * iq, h23,
      h03, h13, h23, (qx * qx + qy * qy + qz * qz + s_pp - a3 * a3) * iq};
    out.rows[i] = {a0, a1, a2, a3};
  }
  return out;
}

inline Row4 mat_vec(const std::array<double, 16> & h, const Row4 & v)
{
  return {h[0] * v[0] + h[1] * v[1] + h[2] * v[2] + h[3] * v[3],
    h[4] * v[0] + h[5] * v[1] + h[6] * v[2] + h[7] * v[3],
    h[8] * v[0] + h[9] * v[1] + h[10] * v[2] + h[11] * v[3],
    h[12] * v[0] + h[13] * v[1] + h[14] * v[2] + h[15] * v[3]};
}

/// Unit (dr/dX) A^-1 with A^-1 = adj(A) / det.
inline Row4 to_q(const Row4 & dr_dx, const Mat4 & cols, double det)
{
  Row4 gq;
  for (int n = 0; n < 4; ++n) {
    const Row4 & c = cols[n];
    gq[n] = (dr_dx[0] * c[0] + dr_dx[1] * c[1] + dr_dx[2] * c[2] + dr_dx[3] * c[3]) / det;
  }
  const double norm = std::sqrt(0.0 + gq[0] * gq[0] + gq[1] * gq[1] + gq[2] * gq[2] +
      gq[3] * gq[3]);
  if (!(norm > 0.0 && std::isfinite(norm))) {return {NAN, NAN, NAN, NAN};}
  return {gq[0] / norm, gq[1] / norm, gq[2] / norm, gq[3] / norm};
}

}  // namespace detail

/// Escape of pose with the indices `known` of this very pose (their adjugate and angles are
/// reused, as the monitor does).
inline Escape escape(
  const Geometry & g, const Pose & pose, double det_jd_limit, double omega_limit_deg,
  const Indices & known)
{
  const detail::LegHessians legs = detail::leg_hessians(g, pose);
  const auto & hess = legs.hess;
  const double ct = std::cos(pose[2]), st = std::sin(pose[2]);
  const double det = known.det_jd;
  const Mat4 & cols = known.x_dots;
  const int best = detail::dominant(known.omega_deg);
  const double omega = known.omega_deg[best];
  const double r_det = std::fabs(det) / det_jd_limit, r_om = omega / omega_limit_deg;
  Escape out;
  if (!(std::isfinite(det) && std::fabs(det) >= kSingularDet)) {
    out.binding_det = true;
    out.ratio = r_det;
    return out;
  }
  std::array<Row4, 4> own;
  for (int m = 0; m < 4; ++m) {
    own[m] = detail::mat_vec(hess[m], cols[m]);
  }
  Row4 d_det;
  for (int k = 0; k < 4; ++k) {
    d_det[k] = own[0][k] + own[1][k] + own[2][k] + own[3][k];
  }
  if (r_det <= r_om) {
    const double sign = det > 0 ? 1.0 : -1.0;
    out.binding_det = true;
    out.ratio = r_det;
    for (int k = 0; k < 4; ++k) {
      out.dr_dx[k] = sign * d_det[k] / det_jd_limit;
    }
    out.escape_q = detail::to_q(out.dr_dx, cols, det);
    return out;
  }
  out.binding_det = false;
  out.ratio = r_om;
  const int i = kPairs[best][0], j = kPairs[best][1];
  // du[n][k] = d(theta_dot, psi_dot of u_n) / dX_k, then dw[n][k] = d w_n / dX_k
  std::array<std::array<Vec3, 4>, 2> dw;
  const int ns[2] = {i, j};
  for (int side = 0; side < 2; ++side) {
    const int n = ns[side];
    std::array<Row4, 4> h;
    for (int m = 0; m < 4; ++m) {
      h[m] = detail::mat_vec(hess[m], cols[n]);
    }
    const double t = cols[n][2], p = cols[n][3];
    for (int k = 0; k < 4; ++k) {
      const double dth = (d_det[k] * t - cols[0][2] * h[0][k] - cols[1][2] * h[1][k] -
        cols[2][2] * h[2][k] - cols[3][2] * h[3][k]) / det;
      const double dps = (d_det[k] * p - cols[0][3] * h[0][k] - cols[1][3] * h[1][k] -
        cols[2][3] * h[2][k] - cols[3][3] * h[3][k]) / det;
      dw[side][k] = {st * dps + (k == 2 ? ct * cols[n][3] : 0.0), dth,
        ct * dps - (k == 2 ? st * cols[n][3] : 0.0)};
    }
  }
  const Vec3 a{st * cols[i][3], cols[i][2], ct * cols[i][3]};
  const Vec3 b{st * cols[j][3], cols[j][2], ct * cols[j][3]};
  const Vec3 c{a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
  const double d = a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
  const double nc = std::sqrt(c[0] * c[0] + c[1] * c[1] + c[2] * c[2]);
  if (nc == 0.0) {return out;}
  const double s = d < 0 ? -1.0 : 1.0;
  for (int k = 0; k < 4; ++k) {
    const Vec3 & da = dw[0][k];
    const Vec3 & db = dw[1][k];
    const Vec3 dc{da[1] * b[2] - da[2] * b[1] + a[1] * db[2] - a[2] * db[1],
      da[2] * b[0] - da[0] * b[2] + a[2] * db[0] - a[0] * db[2],
      da[0] * b[1] - da[1] * b[0] + a[0] * db[1] - a[1] * db[0]};
    const double dd = da[0] * b[0] + da[1] * b[1] + da[2] * b[2] + a[0] * db[0] + a[1] * db[1] +
      a[2] * db[2];
    const double d_nc = (dc[0] * c[0] + dc[1] * c[1] + dc[2] * c[2]) / nc;
    const double d_omega = ((std::fabs(d) * d_nc - nc * s * dd) / (nc * nc + d * d)) * kRadToDeg;
    out.dr_dx[k] = d_omega / omega_limit_deg;
  }
  out.escape_q = detail::to_q(out.dr_dx, cols, det);
  return out;
}

/// Escape of pose, its indices computed here.
inline Escape escape(
  const Geometry & g, const Pose & pose, double det_jd_limit, double omega_limit_deg)
{
  return escape(g, pose, det_jd_limit, omega_limit_deg, indices(g, pose));
}

}  // namespace pr_singularity_core
