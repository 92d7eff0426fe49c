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
// Approaching a singularity (monitoring/approach.py Approach): the speed scale before the stop
// and the time left to the limit from least-squares slopes over a sliding window, kept as
// running sums (O(1) per sample), re-based every kRebaseS.
#pragma once

#include <cmath>
#include <deque>

#include "pr_singularity_core/geometry.hpp"

namespace pr_singularity_core
{

constexpr int kMinSamples = 3;
constexpr double kRebaseS = 10.0;

/// clip((r - 1) / band, 0, 1); a zero band is a step at r = 1.
inline double band_scale(double r, double band)
{
  if (!(r > 1.0)) {return 0.0;}
  if (band <= 0.0) {return 1.0;}
  return detail::py_min2((r - 1.0) / band, 1.0);
}

struct ApproachResult
{
  double speed_scale{};
  double time_to_limit_s{};
};

class Approach
{
public:
  Approach(
    double warn_margin, double leaving_multiplier = 1.0, double velocity_window_s = 0.1,
    double prediction_horizon_s = 0.5)
  : warn_margin_(warn_margin), leaving_multiplier_(leaving_multiplier),
    velocity_window_s_(velocity_window_s), prediction_horizon_s_(prediction_horizon_s) {}

  /// Forget the slope's samples (a re-based or restarted stream).
  void clear()
  {
    window_.clear();
    for (double & s : sums_) {s = 0.0;}
  }

  double scale() const {return scale_;}
  std::size_t samples() const {return window_.size();}

  /// (speed_scale, time_to_limit_s) after one judged sample; a NaN index gives (0, NaN).
  ApproachResult update(double stamp, double r_det, double r_om, bool stopped)
  {
    const double r = detail::py_min2(r_det, r_om);
    if (!std::isfinite(r)) {
      scale_ = 0.0;
      return {0.0, NAN};
    }
    if (!window_.empty() && stamp < window_.back().t) {clear();}
    if (window_.empty()) {t0_ = stamp;}
    const Sample sample{stamp, r_det, r_om};
    window_.push_back(sample);
    add(sample, 1.0);
    while (stamp - window_.front().t > velocity_window_s_) {
      add(window_.front(), -1.0);
      window_.pop_front();
    }
    if (stamp - t0_ > kRebaseS) {rebase(window_.front().t);}
    const double ttl = r <= 1.0 ? 0.0 : detail::py_min2(time_to_limit(1), time_to_limit(2));
    if (stopped) {
      scale_ = 0.0;
      return {0.0, ttl};
    }
    const double approach = band_scale(r, warn_margin_);
    const double leaving = band_scale(r, warn_margin_ * leaving_multiplier_);
    scale_ = detail::py_min2(approach, scale_ > leaving ? scale_ : leaving);
    return {scale_, ttl};
  }

  /// The limit is less than prediction_horizon_s away.
  bool predicted(double ttl) const {return ttl < prediction_horizon_s_;}

private:
  struct Sample
  {
    double t, r_det, r_om;
  };

  void add(const Sample & s, double sign)
  {
    const double d = s.t - t0_;
    sums_[0] += sign * d;
    sums_[1] += sign * d * d;
    sums_[2] += sign * s.r_det;
    sums_[3] += sign * d * s.r_det;
    sums_[4] += sign * s.r_om;
    sums_[5] += sign * d * s.r_om;
  }

  void rebase(double t0)
  {
    t0_ = t0;
    for (double & s : sums_) {s = 0.0;}
    for (const Sample & s : window_) {add(s, 1.0);}
  }

  double time_to_limit(int index) const
  {
    const double n = static_cast<double>(window_.size());
    if (window_.size() < static_cast<std::size_t>(kMinSamples)) {return NAN;}
    const double s_t = sums_[0], s_tt = sums_[1];
    const double s_r = sums_[2 * index], s_tr = sums_[2 * index + 1];
    const double stt = s_tt - s_t * s_t / n;
    if (!(stt > 1e-12 * (1e-300 > s_tt ? 1e-300 : s_tt))) {return NAN;}
    const double slope = (s_tr - s_t * s_r / n) / stt;
    if (!(slope < 0.0)) {return INFINITY;}
    const double newest = index == 1 ? window_.back().r_det : window_.back().r_om;
    return (newest - 1.0) / -slope;
  }

  double warn_margin_, leaving_multiplier_, velocity_window_s_, prediction_horizon_s_;
  std::deque<Sample> window_;
  double scale_{0.0};
  double t0_{0.0};
  double sums_[6]{};
};

}  // namespace pr_singularity_core
