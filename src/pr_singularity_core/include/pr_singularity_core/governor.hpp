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
// The singularity governor's step (governor/core.py and governor/margin.py): the same modes,
// margins, 4x4 solve, projection and checks, in the reference's order of operations (plain
// IEEE doubles there too, no BLAS or LAPACK), built without fused multiply-add like the rest
// of the core: test_governor_compiled.py holds the two to 1e-12 over whole sequences.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <deque>
#include <string>
#include <utility>

#include "pr_singularity_core/indices.hpp"
#include "pr_singularity_core/track.hpp"

namespace pr_singularity_core
{

/// GovernorConfig's fields (governor/config.py; checked there, not here).
struct GovernorConfig
{
  double det_jd_limit{};
  std::array<double, 6> pair_limits{};   // 0: not judged
  double max_speed_m_s{};
  double max_accel_m_s2{};
  double period_s{};
  double band{};
  double margin_floor{};
  double k_noise{};
  double k_clearance{};
  double noise_m{};
  double noise_deg{};
  double clearance_sigma_m{};
  double stroke_margin_m{};
  double reach_m{};
  int max_sign_changes_per_s{};
  double fd_step{};
  double near_ratio{};
  double max_jump_m{};
};

enum class GovernorMode : int {kFollowing = 0, kDeviating = 1, kRejoining = 2, kHolding = 3};

struct GovernorOutput
{
  Row4 q{};
  GovernorMode mode{GovernorMode::kHolding};
  std::string reason;
  double deviation_m{};
  double r_ref{};
  double r_cmd{};
  double margin{};
  bool ref_safe{};
};

using Ratios = std::array<double, 7>;

namespace gov
{

constexpr double kTrackTolM = 1e-9;
constexpr int kDykstraSweeps = 40;
constexpr double kLinearSlack = 0.02;
constexpr double kWeightFloor = 0.05;
constexpr double kSegmentM = 0.002;
constexpr double kPoseTolM = 1e-6;
constexpr int kStallTicks = 50;
constexpr double kStallGoalM = 1e-4;
constexpr double kSlideFraction = 0.25;
constexpr double kPi = 3.14159265358979323846;

/// Python's max(a, b) / min(a, b): the first argument unless the second compares greater /
/// smaller (so NaN handling follows the reference).
inline double pmax(double a, double b) {return b > a ? b : a;}
inline double pmin(double a, double b) {return b < a ? b : a;}

/// numpy's max / min over values: NaN if any is NaN.
template<std::size_t N>
double np_max(const std::array<double, N> & v)
{
  double out = v[0];
  for (std::size_t i = 0; i < N; ++i) {
    if (std::isnan(v[i])) {
      return NAN;
    }
    out = i == 0 ? v[i] : (v[i] > out ? v[i] : out);
  }
  return out;
}

template<std::size_t N>
double np_min(const std::array<double, N> & v)
{
  double out = v[0];
  for (std::size_t i = 0; i < N; ++i) {
    if (std::isnan(v[i])) {
      return NAN;
    }
    out = i == 0 ? v[i] : (v[i] < out ? v[i] : out);
  }
  return out;
}

inline bool all_finite(const Row4 & v)
{
  return std::isfinite(v[0]) && std::isfinite(v[1]) && std::isfinite(v[2]) &&
         std::isfinite(v[3]);
}

inline double max_abs_diff(const Row4 & a, const Row4 & b)
{
  return np_max(Row4{std::fabs(a[0] - b[0]), std::fabs(a[1] - b[1]), std::fabs(a[2] - b[2]),
             std::fabs(a[3] - b[3])});
}

/// margin.ratios: the seven r_j (inf for a pair not judged).
inline Ratios ratios(const Indices & ind, const GovernorConfig & c)
{
  Ratios out;
  out[0] = std::fabs(ind.det_jd) / c.det_jd_limit;
  for (int p = 0; p < 6; ++p) {
    out[1 + p] = c.pair_limits[p] == 0.0 ? INFINITY : ind.omega_deg[p] / c.pair_limits[p];
  }
  return out;
}

struct Local
{
  Ratios r{};
  std::array<Row4, 7> dr_dq{};
  std::array<Row4, 7> dr_dx{};
};

/// Solve M y = rhs (4x4, partial pivoting); false if a pivot is exactly zero.
inline bool solve4(Mat4 m, Row4 & rhs)
{
  for (int k = 0; k < 4; ++k) {
    int piv = k;
    for (int i = k + 1; i < 4; ++i) {
      if (std::fabs(m[i][k]) > std::fabs(m[piv][k])) {
        piv = i;
      }
    }
    if (m[piv][k] == 0.0) {
      return false;
    }
    std::swap(m[k], m[piv]);
    std::swap(rhs[k], rhs[piv]);
    for (int i = k + 1; i < 4; ++i) {
      const double f = m[i][k] / m[k][k];
      for (int j = k; j < 4; ++j) {
        m[i][j] -= f * m[k][j];
      }
      rhs[i] -= f * rhs[k];
    }
  }
  for (int k = 3; k >= 0; --k) {
    double s = rhs[k];
    for (int j = k + 1; j < 4; ++j) {
      s -= m[k][j] * rhs[j];
    }
    rhs[k] = s / m[k][k];
  }
  return true;
}

/// margin.local: r_j and their gradients at pose; false where dq/dX is singular or an index is
/// not finite.
inline bool local(const Geometry & g, const Pose & pose, const GovernorConfig & c, Local & out)
{
  const Indices base = indices(g, pose);
  out.r = ratios(base, c);
  for (double v : out.r) {
    if (std::isnan(v)) {
      return false;
    }
  }
  Mat4 a{};                         // a[row][col] = dq_row / dX_col
  for (auto & row : out.dr_dx) {
    row = {0.0, 0.0, 0.0, 0.0};
  }
  for (int i = 0; i < 4; ++i) {
    Pose moved = pose;
    moved[i] += c.fd_step;
    const Indices ind = indices(g, moved);
    const Ratios ri = ratios(ind, c);
    for (int j = 0; j < 7; ++j) {
      if (std::isfinite(out.r[j])) {
        out.dr_dx[j][i] = (ri[j] - out.r[j]) / c.fd_step;
      }
    }
    for (int k = 0; k < 4; ++k) {
      a[k][i] = (ind.q[k] - base.q[k]) / c.fd_step;
    }
  }
  Mat4 at{};                        // dr/dq A = dr/dX, i.e. A^T (dr/dq)^T = (dr/dX)^T
  for (int r = 0; r < 4; ++r) {
    for (int k = 0; k < 4; ++k) {
      at[r][k] = a[k][r];
    }
  }
  for (int j = 0; j < 7; ++j) {
    Row4 y = out.dr_dx[j];
    if (!solve4(at, y) || !all_finite(y)) {
      return false;
    }
    out.dr_dq[j] = y;
  }
  return true;
}

/// margin.margins: m_j for the indices at loc.
inline Ratios margins(
  const Local & loc, const GovernorConfig & c, const Row4 & error_q,
  const Row4 & velocity_q)
{
  const double deg = c.noise_deg * (kPi / 180.0);
  const Row4 s_x{c.noise_m, c.noise_m, deg, deg};
  double speed = std::fabs(velocity_q[0]);        // Python's max over a generator
  for (int i = 1; i < 4; ++i) {
    speed = pmax(speed, std::fabs(velocity_q[i]));
  }
  const double kn2 = c.k_noise * c.k_noise, kc2 = c.k_clearance * c.k_clearance;
  Ratios out;
  for (int j = 0; j < 7; ++j) {
    double sx = 0.0, sq = 0.0, track = 0.0, dot = 0.0;
    for (int i = 0; i < 4; ++i) {
      const double ex = loc.dr_dx[j][i] * s_x[i];
      const double eq = loc.dr_dq[j][i] * c.clearance_sigma_m;
      sx += ex * ex;
      sq += eq * eq;
      const double t = -loc.dr_dq[j][i] * error_q[i];
      track += t > 0.0 ? t : 0.0;
      dot += loc.dr_dq[j][i] * velocity_q[i];
    }
    const double noise = std::sqrt(kn2 * sx + kc2 * sq);
    const double neg = -dot;
    const double brake = (neg > 0.0 ? neg : 0.0) * speed / (2.0 * c.max_accel_m_s2);
    const double nt = noise + track;
    out[j] = (nt > c.margin_floor ? nt : c.margin_floor) + brake;
  }
  return out;
}

}  // namespace gov

/// governor/core.py's Governor, one per robot; step() once per reference sample.
class Governor
{
public:
  Governor(const Geometry & g, const GovernorConfig & c, const Row4 & q_min, const Row4 & q_max)
  : g_(g), c_(c)
  {
    q_min_ = q_min;
    q_max_ = q_max;
    for (int i = 0; i < 4; ++i) {
      lo_[i] = q_min[i] + c.stroke_margin_m;
      hi_[i] = q_max[i] - c.stroke_margin_m;
    }
    judged_[0] = true;
    for (int p = 0; p < 6; ++p) {
      judged_[1 + p] = c.pair_limits[p] > 0.0;
    }
  }

  bool started() const {return started_;}
  GovernorMode mode() const {return mode_;}

  void start(const Row4 & q, const Pose & pose)
  {
    v_ = q;
    pose_v_ = pose_ref_ = pose;
    has_pose_ref_ = true;
    const double det = indices(g_, pose_v_).det_jd;
    mode_sign_ = (det == det && det != 0.0) ? std::copysign(1.0, det) : 0.0;
    u_ = {0.0, 0.0, 0.0, 0.0};
    has_ref_prev_ = false;
    mode_ = GovernorMode::kRejoining;
    stalled_ = 0;
    started_ = true;
  }

  /// One step; pose_ref / q_meas may be null; hold non-empty: hold where the robot is.
  GovernorOutput step(
    const Row4 & ref, const Pose * pose_ref_in, const Row4 * q_meas_in,
    const std::string & hold)
  {
    const double period = c_.period_s;
    t_ += period;
    const bool finite = gov::all_finite(ref);
    const Row4 * q_meas = q_meas_in != nullptr && gov::all_finite(*q_meas_in) ? q_meas_in :
      nullptr;
    const bool given = pose_ref_in != nullptr && finite && pose_matches(*pose_ref_in, ref);
    bool have_pose = given;
    Pose pose_ref{};
    if (given) {
      pose_ref = *pose_ref_in;
    } else if (finite) {
      have_pose = solve_ref(ref, pose_ref);
    }
    Ratios r_ref;
    bool ref_sign_ok = false;
    if (have_pose) {
      const Indices ind_ref = indices(g_, pose_ref);
      r_ref = gov::ratios(ind_ref, c_);
      ref_sign_ok = sign_ok(ind_ref.det_jd);
      if (ref_sign_ok || !given) {   // a given pose off the mode is judged, not tracked from
        pose_ref_ = pose_ref;
      }
    } else {
      r_ref.fill(NAN);
    }
    const double r_ref_min = judged_min(r_ref);
    const bool ref_safe = ref_sign_ok && r_ref_min > 1.0;
    Row4 ref_vel{0.0, 0.0, 0.0, 0.0};
    if (has_ref_prev_) {
      for (int i = 0; i < 4; ++i) {
        ref_vel[i] = (ref[i] - ref_prev_[i]) / period;
      }
    }
    ref_prev_ = ref;
    has_ref_prev_ = true;
    Row4 av{}, aa{};
    for (int i = 0; i < 4; ++i) {
      av[i] = std::fabs(ref_vel[i]);
      aa[i] = std::fabs(ref_vel[i] - u_[i]);
    }
    const bool fast = gov::np_max(av) > c_.max_speed_m_s * (1 + 1e-9) ||
      gov::np_max(aa) > c_.max_accel_m_s2 * period * (1 + 1e-9);
    const double jump = finite ? gov::max_abs_diff(ref, v_) : INFINITY;
    if (!hold.empty()) {
      return hold_at(ref, r_ref_min, ref_safe, hold, q_meas, nullptr);
    }
    if (mode_ == GovernorMode::kFollowing && ref_sign_ok && inside(ref) &&
      r_ref_min >= c_.near_ratio && jump <= gov::kSegmentM)
    {
      return follow(ref, r_ref_min, ref_safe, nullptr);
    }
    gov::Local loc;
    if (!gov::local(g_, pose_v_, c_, loc)) {
      return hold_at(
        ref, r_ref_min, ref_safe, "no gradient at the command (singular)", nullptr,
        nullptr);
    }
    Row4 error{0.0, 0.0, 0.0, 0.0};
    if (q_meas != nullptr) {
      for (int i = 0; i < 4; ++i) {
        error[i] = (*q_meas)[i] - v_[i];
      }
    }
    const Ratios m = gov::margins(loc, c_, error, u_);
    bool ok_ref = ref_sign_ok && inside(ref);
    for (int j = 0; j < 7 && ok_ref; ++j) {
      if (judged_[j] && !(r_ref[j] >= 1.0 + m[j])) {
        ok_ref = false;
      }
    }
    bool banded = ok_ref;
    for (int j = 0; j < 7 && banded; ++j) {
      if (judged_[j] && !(r_ref[j] >= 1.0 + m[j] + c_.band)) {
        banded = false;
      }
    }
    std::string why;
    if (mode_ == GovernorMode::kFollowing && ok_ref) {
      if (jump > c_.max_jump_m) {
        char text[128];
        std::snprintf(
          text, sizeof(text),
          "the reference jumped %.1f mm in one sample: caught up with at bounded speed",
          jump * 1000);
        why = text;
      } else if (!segment_ok(ref, m)) {
        why = "the straight step to the reference crosses the margin";
      } else {
        return follow(ref, r_ref_min, ref_safe, &m);
      }
    }
    if ((mode_ == GovernorMode::kDeviating || mode_ == GovernorMode::kHolding) && banded) {
      mode_ = GovernorMode::kRejoining;
    } else if (mode_ == GovernorMode::kRejoining && !ok_ref) {
      mode_ = GovernorMode::kDeviating;
    } else if (mode_ == GovernorMode::kFollowing) {
      mode_ = GovernorMode::kDeviating;
    }
    if (!ref_sign_ok) {
      const char * text = !have_pose ?
        "the reference cannot be solved on the assembly branch" :
        "the reference leaves the assembly mode (det_jd changes sign)";
      return hold_at(ref, r_ref_min, ref_safe, text, nullptr, &m);
    }
    if (mode_ == GovernorMode::kRejoining && !fast && ok_ref) {
      Row4 delta;
      for (int i = 0; i < 4; ++i) {
        delta[i] = ref[i] - v_[i];
      }
      Pose pose;
      Ratios r;
      if (within_limits(delta) && check(ref, m, 0.0, pose, r)) {
        return follow(ref, r_ref_min, ref_safe, &m);
      }
    }
    if (!inside(ref)) {
      why = "the reference is outside the strokes (less stroke_margin_m)";
    } else if (why.empty() && ok_ref && gov::np_max(av) > c_.max_speed_m_s) {
      why = "catching up with a fast reference";
    }
    Row4 goal;
    if (!project(ref, loc, m, goal) || gov::max_abs_diff(goal, ref) > c_.reach_m) {
      char text[256];
      std::snprintf(
        text, sizeof(text), "no admissible command within %g mm of the reference",
        c_.reach_m * 1000);
      std::string reason = text;
      if (!why.empty()) {
        reason += " (" + why + ")";
      }
      return hold_at(ref, r_ref_min, ref_safe, reason, nullptr, &m);
    }
    return move(ref, goal, loc, m, deficit(loc.r, m), r_ref_min, ref_safe, why);
  }

private:
  bool inside(const Row4 & q) const
  {
    for (int i = 0; i < 4; ++i) {
      if (!(q[i] >= lo_[i])) {
        return false;
      }
    }
    for (int i = 0; i < 4; ++i) {
      if (!(q[i] <= hi_[i])) {
        return false;
      }
    }
    return true;
  }

  bool solve(const Pose & start, const Row4 & q, Pose & out) const
  {
    const Tracked tracked = track(g_, start, q, 6, 1e-11);
    if (!(tracked.residual_m <= gov::kTrackTolM)) {
      return false;
    }
    out = tracked.pose;
    return true;
  }

  bool sign_ok(double det) const
  {
    const bool same = !mode_sign_ || std::copysign(1.0, det) == mode_sign_;
    return det == det && det != 0.0 && same;
  }

  double judged_min(const Ratios & r) const
  {
    bool any = false;
    double out = NAN;
    for (int j = 0; j < 7; ++j) {
      if (judged_[j]) {
        out = any ? gov::pmin(out, r[j]) : r[j];
        any = true;
      }
    }
    return out;
  }

  /// min over the judged indices of r_j - (1 + m_j) (NaN if any is NaN).
  double deficit(const Ratios & r, const Ratios & m) const
  {
    double d = INFINITY;
    for (int j = 0; j < 7; ++j) {
      if (judged_[j]) {
        const double e = r[j] - (1.0 + m[j]);
        if (e != e) {
          return NAN;
        }
        d = e < d ? e : d;
      }
    }
    return d;
  }

  /// c admissible under m (floor < 0: or nearer admissible than the command's own deficit).
  bool check(const Row4 & c, const Ratios & m, double floor, Pose & pose, Ratios & r) const
  {
    return check_from(pose_v_, c, m, floor, pose, r);
  }

  /// check() with c's pose solved from start (segment_ok walks the step with it).
  bool check_from(
    const Pose & start, const Row4 & c, const Ratios & m, double floor, Pose & pose,
    Ratios & r) const
  {
    if (!inside(c) || !solve(start, c, pose)) {
      return false;
    }
    const Indices ind = indices(g_, pose);
    r = gov::ratios(ind, c_);
    if (!sign_ok(ind.det_jd)) {
      return false;
    }
    for (int j = 0; j < 7; ++j) {
      if (judged_[j] && !(r[j] >= 1.0 + m[j])) {
        return floor < 0.0 && deficit(r, m) > floor;
      }
    }
    return true;
  }

  bool pose_matches(const Pose & pose, const Row4 & ref) const
  {
    if (!gov::all_finite(pose)) {
      return false;
    }
    const Row4 q = inverse(g_, pose);
    for (int i = 0; i < 4; ++i) {
      if (!(std::fabs(q[i] - ref[i]) <= gov::kPoseTolM)) {
        return false;
      }
    }
    return true;
  }

  /// The reference's pose along the reference, or from the command's after a jump (core.py).
  bool solve_ref(const Row4 & ref, Pose & out) const
  {
    const bool jumped = !has_ref_prev_ || !(gov::max_abs_diff(ref, ref_prev_) <= c_.max_jump_m);
    const Pose & first = jumped ? pose_v_ : pose_ref_;
    const Pose & second = jumped ? pose_ref_ : pose_v_;
    Pose pose{};
    const bool got = solve(first, ref, pose);
    if (got && (!jumped || sign_ok(indices(g_, pose).det_jd))) {
      out = pose;
      return true;
    }
    Pose again{};
    if (solve(second, ref, again)) {
      out = again;
      return true;
    }
    if (got) {
      out = pose;
    }
    return got;
  }

  /// Every point of the straight step v -> ref, every <= kSegmentM, admissible under m.
  bool segment_ok(const Row4 & ref, const Ratios & m) const
  {
    const int n = static_cast<int>(std::ceil(gov::max_abs_diff(ref, v_) / gov::kSegmentM));
    Pose pose = pose_v_;
    for (int k = 1; k < n; ++k) {
      const double f = static_cast<double>(k) / n;
      Row4 c;
      for (int i = 0; i < 4; ++i) {
        c[i] = v_[i] + (ref[i] - v_[i]) * f;
      }
      Pose next;
      Ratios r;
      if (!check_from(pose, c, m, 0.0, next, r)) {
        return false;
      }
      pose = next;
    }
    return true;
  }

  bool within_limits(const Row4 & delta) const
  {
    const double period = c_.period_s;
    for (int i = 0; i < 4; ++i) {
      if (!(std::fabs(delta[i]) <= c_.max_speed_m_s * period)) {
        return false;
      }
    }
    for (int i = 0; i < 4; ++i) {
      if (!(std::fabs(delta[i] / period - u_[i]) <= c_.max_accel_m_s2 * period)) {
        return false;
      }
    }
    return true;
  }

  Row4 clip(const Row4 & delta) const
  {
    const double period = c_.period_s;
    const double vmax = c_.max_speed_m_s * period, dv = c_.max_accel_m_s2 * period * period;
    Row4 out;
    for (int i = 0; i < 4; ++i) {
      const double a = u_[i] * period - dv, b = u_[i] * period + dv;
      const double lo = std::isnan(a) ? a : (a > -vmax ? a : -vmax);     // np.maximum
      const double hi = std::isnan(b) ? b : (b < vmax ? b : vmax);       // np.minimum
      double x = delta[i];
      x = std::isnan(x) || std::isnan(lo) ? NAN : (x > lo ? x : lo);    // np.clip
      x = std::isnan(x) || std::isnan(hi) ? NAN : (x < hi ? x : hi);
      out[i] = x;
    }
    return out;
  }

  bool project(const Row4 & ref, const gov::Local & loc, const Ratios & m, Row4 & out) const
  {
    struct RowC {Row4 a; Row4 aw; double norm2; double b;};
    std::array<RowC, 7> rows;
    int n = 0;
    for (int j = 0; j < 7; ++j) {
      if (!judged_[j] || !std::isfinite(loc.r[j])) {
        continue;
      }
      if (loc.r[j] > 1.0 + m[j] + c_.band + 0.5) {
        continue;
      }
      const Row4 & a = loc.dr_dq[j];
      double norm2 = 0.0, av = 0.0;
      for (int i = 0; i < 4; ++i) {
        norm2 += a[i] * a[i];
      }
      if (norm2 <= 0.0) {
        continue;
      }
      for (int i = 0; i < 4; ++i) {
        av += a[i] * v_[i];
      }
      rows[n++] = {a, a, 0.0, 1.0 + m[j] + gov::kLinearSlack - loc.r[j] + av};
    }
    Row4 x = ref;
    Row4 w{1.0, 1.0, 1.0, 1.0};   // weights: |dr/dq| of the index the reference breaks most
    if (n) {
      int worst = 0;
      double worst_gap = 0.0;
      for (int s = 0; s < n; ++s) {
        double ax = 0.0;
        for (int i = 0; i < 4; ++i) {
          ax += rows[s].a[i] * x[i];
        }
        const double gap = rows[s].b - ax;
        if (s == 0 || gap > worst_gap) {
          worst = s;
          worst_gap = gap;
        }
      }
      const Row4 & a = rows[worst].a;
      double top = std::fabs(a[0]);
      for (int i = 1; i < 4; ++i) {
        top = gov::pmax(top, std::fabs(a[i]));
      }
      for (int i = 0; i < 4; ++i) {
        w[i] = gov::pmax(std::fabs(a[i]), gov::kWeightFloor * top);
      }
    }
    for (int s = 0; s < n; ++s) {
      double norm2 = 0.0;
      for (int i = 0; i < 4; ++i) {
        rows[s].aw[i] = rows[s].a[i] / w[i];
        norm2 += rows[s].a[i] * rows[s].aw[i];
      }
      rows[s].norm2 = norm2;
    }
    const int sets = n + 1;
    std::array<Row4, 8> corr{};
    const int sweeps = n ? gov::kDykstraSweeps : 1;
    for (int k = 0; k < sweeps; ++k) {
      double moved = 0.0;
      for (int s = 0; s < sets; ++s) {
        Row4 y, p;
        for (int i = 0; i < 4; ++i) {
          y[i] = x[i] + corr[s][i];
        }
        if (s < n) {
          const RowC & row = rows[s];
          double ay = 0.0;
          for (int i = 0; i < 4; ++i) {
            ay += row.a[i] * y[i];
          }
          const double gap = row.b - ay;
          if (gap > 0.0) {
            for (int i = 0; i < 4; ++i) {
              p[i] = y[i] + gap / row.norm2 * row.aw[i];
            }
          } else {
            p = y;
          }
        } else {
          for (int i = 0; i < 4; ++i) {
            p[i] = gov::pmin(gov::pmax(y[i], lo_[i]), hi_[i]);
          }
        }
        double d = 0.0;
        for (int i = 0; i < 4; ++i) {
          corr[s][i] = y[i] - p[i];
          const double e = std::fabs(p[i] - x[i]);
          d = i == 0 ? e : gov::pmax(d, e);
        }
        moved = gov::pmax(moved, d);
        x = p;
      }
      if (moved < 1e-13) {
        break;
      }
    }
    for (int s = 0; s < n; ++s) {
      double ax = 0.0;
      for (int i = 0; i < 4; ++i) {
        ax += rows[s].a[i] * x[i];
      }
      if (ax < rows[s].b - 1e-9) {
        return false;
      }
    }
    out = x;
    return inside(out);
  }

  Row4 guard_flips(const Row4 & c, const Row4 & ref)
  {
    Row4 out = c;
    for (int i = 0; i < 4; ++i) {
      const double b = v_[i] - ref[i];   // the side the command is on now (see core.py)
      if (std::fabs(b) >= 1e-7) {
        dev_sign_[i] = std::copysign(1.0, b);
      }
      const double d = c[i] - ref[i];
      const double s = std::fabs(d) < 1e-7 ? 0.0 : std::copysign(1.0, d);
      std::deque<double> & window = flips_[i];
      while (!window.empty() && t_ - window.front() > 1.0) {
        window.pop_front();
      }
      if (s != 0.0 && dev_sign_[i] != 0.0 && s != dev_sign_[i]) {
        if (static_cast<int>(window.size()) >= c_.max_sign_changes_per_s) {
          // towards the reference at most max_speed, never past it (see core.py)
          const double vmax = c_.max_speed_m_s * c_.period_s;
          out[i] = v_[i] + std::min(std::max(ref[i] - v_[i], -vmax), vmax);
          continue;
        }
        window.push_back(t_);
      }
      if (s != 0.0) {
        dev_sign_[i] = s;
      }
    }
    return out;
  }

  /// Half the step plus kSlideFraction x max_speed up the binding index's gradient (core.py).
  Row4 slide(const gov::Local & loc, const Ratios & m, const Row4 & delta) const
  {
    int bind = -1;
    double best = 0.0;
    for (int j = 0; j < 7; ++j) {
      if (judged_[j] && std::isfinite(loc.r[j])) {
        const double e = loc.r[j] - m[j];
        if (bind < 0 || e < best) {
          bind = j;
          best = e;
        }
      }
    }
    const double vmax = c_.max_speed_m_s * c_.period_s;
    Row4 g{0.0, 0.0, 0.0, 0.0};
    if (bind >= 0) {
      g = loc.dr_dq[bind];
    }
    double top = 0.0;
    for (int i = 0; i < 4; ++i) {
      top = std::fabs(g[i]) > top ? std::fabs(g[i]) : top;
    }
    Row4 s;
    for (int i = 0; i < 4; ++i) {
      const double esc = top > 0.0 ? g[i] / top * gov::kSlideFraction * vmax : 0.0;
      s[i] = 0.5 * delta[i] + esc;
    }
    return clip(s);
  }

  GovernorOutput move(
    const Row4 & ref, const Row4 & goal, const gov::Local & loc, const Ratios & m, double d0,
    double r_ref_min, bool ref_safe, const std::string & why)
  {
    Row4 d;
    for (int i = 0; i < 4; ++i) {
      d[i] = goal[i] - v_[i];
    }
    const Row4 delta = clip(d);
    const Row4 gentlest = clip(Row4{0.0, 0.0, 0.0, 0.0});
    const Row4 half{0.5 * delta[0], 0.5 * delta[1], 0.5 * delta[2], 0.5 * delta[3]};
    const Row4 slid = slide(loc, m, delta);
    for (const Row4 * cand : {&delta, &half, &slid, &gentlest}) {
      Row4 moved;
      for (int i = 0; i < 4; ++i) {
        moved[i] = v_[i] + (*cand)[i];
      }
      const Row4 c = guard_flips(moved, ref);
      Pose pose;
      Ratios r;
      if (check(c, m, d0, pose, r)) {
        const bool blocked = gov::max_abs_diff(c, v_) <= 1e-12 &&
          gov::max_abs_diff(goal, v_) > gov::kStallGoalM;
        stalled_ = blocked ? stalled_ + 1 : 0;
        if (stalled_ >= gov::kStallTicks) {
          return hold_at(
            ref, r_ref_min, ref_safe, "no admissible step towards the reference (stalled)",
            nullptr, &m);
        }
        mode_ = mode_ == GovernorMode::kRejoining ? GovernorMode::kRejoining :
          GovernorMode::kDeviating;
        std::string reason = why;
        if (reason.empty()) {
          reason = d0 < 0.0 ? "recovering: the command is inside the margin" :
            mode_ == GovernorMode::kRejoining ? "rejoining the reference" :
            "the reference would break the margin";
        }
        return emit(c, pose, r, ref, r_ref_min, ref_safe, reason, m);
      }
    }
    return hold_at(ref, r_ref_min, ref_safe, "no admissible step", nullptr, &m);
  }

  GovernorOutput emit(
    const Row4 & c, const Pose & pose, const Ratios & r, const Row4 & ref,
    double r_ref_min, bool ref_safe, const std::string & reason, const Ratios & m)
  {
    for (int i = 0; i < 4; ++i) {
      u_[i] = (c[i] - v_[i]) / c_.period_s;
    }
    v_ = c;
    pose_v_ = pose;
    int at = 0;                         // det_jd is always judged
    double r_min = r[0];
    for (int j = 1; j < 7; ++j) {
      if (judged_[j] && r[j] < r_min) {
        r_min = r[j];
        at = j;
      }
    }
    GovernorOutput out;
    out.q = c;
    out.mode = mode_;
    out.reason = reason;
    out.deviation_m = gov::max_abs_diff(c, ref);
    out.r_ref = r_ref_min;
    out.r_cmd = r_min;
    out.margin = m[at];
    out.ref_safe = ref_safe;
    return out;
  }

  GovernorOutput follow(const Row4 & ref, double r_ref_min, bool ref_safe, const Ratios * m)
  {
    for (int i = 0; i < 4; ++i) {
      u_[i] = (ref[i] - v_[i]) / c_.period_s;
    }
    v_ = ref;
    pose_v_ = pose_ref_;
    mode_ = GovernorMode::kFollowing;
    stalled_ = 0;                       // (the deviation's last sign is kept: chatter bound)
    GovernorOutput out;
    out.q = ref;
    out.mode = mode_;
    out.deviation_m = 0.0;
    out.r_ref = r_ref_min;
    out.r_cmd = r_ref_min;
    out.margin = m == nullptr ? NAN : gov::np_min(*m);
    out.ref_safe = ref_safe;
    return out;
  }

  GovernorOutput hold_at(
    const Row4 & ref, double r_ref_min, bool ref_safe,
    const std::string & why, const Row4 * q_meas, const Ratios * m)
  {
    mode_ = GovernorMode::kHolding;
    bool moved = false;
    if (q_meas != nullptr && gov::all_finite(*q_meas)) {
      const Row4 & target = *q_meas;
      bool within = true;
      for (int i = 0; i < 4; ++i) {
        within = within && target[i] >= q_min_[i];
      }
      for (int i = 0; i < 4; ++i) {
        within = within && target[i] <= q_max_[i];
      }
      if (within) {
        const double vmax = c_.max_speed_m_s * c_.period_s;
        Row4 delta, c;
        for (int i = 0; i < 4; ++i) {
          const double x = target[i] - v_[i];
          delta[i] = x < -vmax ? -vmax : (x > vmax ? vmax : x);       // np.clip
          c[i] = v_[i] + delta[i];
        }
        Pose pose;
        if (solve(pose_v_, c, pose)) {
          for (int i = 0; i < 4; ++i) {
            u_[i] = delta[i] / c_.period_s;
          }
          v_ = c;
          pose_v_ = pose;
          moved = true;
        }
      }
    }
    if (!moved) {
      u_ = {0.0, 0.0, 0.0, 0.0};
    }
    const Ratios held = gov::ratios(indices(g_, pose_v_), c_);
    GovernorOutput out;
    out.q = v_;
    out.mode = mode_;
    out.reason = why;
    out.deviation_m = gov::all_finite(ref) ? gov::max_abs_diff(v_, ref) : NAN;
    out.r_ref = r_ref_min;
    out.r_cmd = judged_min(held);
    out.margin = m == nullptr ? NAN : gov::np_min(*m);
    out.ref_safe = ref_safe;
    return out;
  }

  Geometry g_;
  GovernorConfig c_;
  Row4 q_min_{}, q_max_{}, lo_{}, hi_{};
  std::array<bool, 7> judged_{};
  bool started_{false};
  Row4 v_{}, u_{};
  Pose pose_v_{}, pose_ref_{};
  bool has_pose_ref_{false};
  Row4 ref_prev_{};
  bool has_ref_prev_{false};
  GovernorMode mode_{GovernorMode::kHolding};
  double mode_sign_{0.0};
  double t_{0.0};
  std::array<std::deque<double>, 4> flips_{};
  Row4 dev_sign_{};
  int stalled_{0};
};

}  // namespace pr_singularity_core
