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
// Python bindings of pr_singularity_core (pybind11): the per-sample calls of the monitor's
// compiled core, a batch entry point for the equivalence test and the bench, and C++-side
// timing loops for the bench (the library as a C++ node calls it, no interpreter in between).
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <algorithm>
#include <chrono>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "pr_singularity_core/pr_singularity_core.hpp"

namespace py = pybind11;
namespace psc = pr_singularity_core;

namespace
{

using Array = py::array_t<double, py::array::c_style | py::array::forcecast>;

std::array<psc::Vec3, 4> points(const Array & a, const char * what)
{
  if (a.ndim() != 2 || a.shape(0) != 4 || a.shape(1) != 3) {
    throw std::invalid_argument(std::string(what) + " must have shape (4, 3)");
  }
  auto r = a.unchecked<2>();
  std::array<psc::Vec3, 4> out;
  for (int i = 0; i < 4; ++i) {
    for (int k = 0; k < 3; ++k) {
      out[i][k] = r(i, k);
    }
  }
  return out;
}

psc::Geometry geometry(const Array & base, const Array & platform)
{
  psc::Geometry g;
  g.base = points(base, "base_points");
  g.platform = points(platform, "platform_points");
  return g;
}

template<std::size_t N>
py::tuple tup(const std::array<double, N> & v)
{
  py::tuple t(N);
  for (std::size_t i = 0; i < N; ++i) {
    t[i] = py::float_(v[i]);
  }
  return t;
}

py::tuple pose4(double x, double z, double th, double ps)
{
  return py::make_tuple(x, z, th, ps);
}

/// SingleIndices field order: q, det_jd, det_jd_raw, omega_deg, dominant_pair, omega_min_deg,
/// linear_gap, w, v, x_dots.
py::tuple indices_tuple(const psc::Indices & ind)
{
  py::tuple w(4), v(4), xd(4);
  for (int i = 0; i < 4; ++i) {
    w[i] = tup(ind.w[i]);
    v[i] = tup(ind.v[i]);
    xd[i] = tup(ind.x_dots[i]);
  }
  return py::make_tuple(tup(ind.q), ind.det_jd, ind.det_jd_raw, tup(ind.omega_deg),
           py::make_tuple(ind.dominant_pair[0], ind.dominant_pair[1]), ind.omega_min_deg,
           ind.linear_gap, w, v, xd);
}

const double * poses_of(const Array & poses, py::ssize_t * n)
{
  if (poses.ndim() != 2 || poses.shape(1) != 4) {
    throw std::invalid_argument("poses must have shape (N, 4)");
  }
  *n = poses.shape(0);
  return poses.data();
}

class Core
{
public:
  Core(const Array & base, const Array & platform)
  : g_(geometry(base, platform)) {}

  py::tuple indices(double x, double z, double th, double ps) const
  {
    return indices_tuple(psc::indices(g_, {x, z, th, ps}));
  }

  py::tuple inverse(double x, double z, double th, double ps) const
  {
    return tup(psc::inverse(g_, {x, z, th, ps}));
  }

  /// Tracked field order: pose, residual_m, iterations, legs (None: not shared with Python),
  /// linear_step (None when no step was taken).
  py::tuple track(
    const std::array<double, 4> & start, const std::array<double, 4> & q, int iterations,
    double tol_m) const
  {
    const psc::Tracked t = psc::track(g_, start, q, iterations, tol_m);
    py::object lin = t.has_linear_step ? py::object(tup(t.linear_step)) : py::none();
    return py::make_tuple(tup(t.pose), t.residual_m, t.iterations, py::none(), lin);
  }

  /// Escape field order: binding ("det_jd" or "omega"), ratio, dr_dx, escape_q.
  py::tuple escape(
    double x, double z, double th, double ps, double det_jd_limit,
    double omega_limit_deg) const
  {
    const psc::Escape e = psc::escape(g_, {x, z, th, ps}, det_jd_limit, omega_limit_deg);
    return py::make_tuple(e.binding_det ? "det_jd" : "omega", e.ratio, tup(e.dr_dx),
             tup(e.escape_q));
  }

  /// Forward kinematics' polish (forward.py _polish): candidates (K, 4) -> (poses (K, 4),
  /// residual_m (K,)) after Newton in lockstep.
  py::tuple polish(const Array & candidates, const std::array<double, 4> & q, int iterations)
  const
  {
    py::ssize_t n = 0;
    const double * c = poses_of(candidates, &n);
    std::vector<psc::Pose> x(static_cast<std::size_t>(n));
    for (py::ssize_t k = 0; k < n; ++k) {
      for (int r = 0; r < 4; ++r) {x[k][r] = c[4 * k + r];}
    }
    std::vector<double> res;
    {
      py::gil_scoped_release release;
      psc::polish(g_, x, q, iterations, res);
    }
    Array poses({n, static_cast<py::ssize_t>(4)});
    Array residual(n);
    auto p = poses.mutable_unchecked<2>();
    auto r = residual.mutable_unchecked<1>();
    for (py::ssize_t k = 0; k < n; ++k) {
      for (int i = 0; i < 4; ++i) {p(k, i) = x[k][i];}
      r(k) = res[k];
    }
    return py::make_tuple(poses, residual);
  }

  py::dict indices_batch(const Array & poses) const
  {
    py::ssize_t n = 0;
    const double * p = poses_of(poses, &n);
    Array q({n, py::ssize_t(4)}), det({n}), raw({n}), omega({n, py::ssize_t(6)});
    Array om_min({n}), gap({n});
    py::array_t<std::int64_t> pair({n, py::ssize_t(2)});
    double * qd = q.mutable_data(), * dd = det.mutable_data(), * rd = raw.mutable_data();
    double * od = omega.mutable_data(), * md = om_min.mutable_data(), * gd = gap.mutable_data();
    std::int64_t * pd = pair.mutable_data();
    auto block = [&](py::ssize_t from, py::ssize_t to) {
        for (py::ssize_t k = from; k < to; ++k) {
          const psc::Indices ind = psc::indices(g_, {p[4 * k], p[4 * k + 1], p[4 * k + 2],
                p[4 * k + 3]});
          for (int i = 0; i < 4; ++i) {qd[4 * k + i] = ind.q[i];}
          for (int i = 0; i < 6; ++i) {od[6 * k + i] = ind.omega_deg[i];}
          dd[k] = ind.det_jd;
          rd[k] = ind.det_jd_raw;
          md[k] = ind.omega_min_deg;
          gd[k] = ind.linear_gap;
          pd[2 * k] = ind.dominant_pair[0];
          pd[2 * k + 1] = ind.dominant_pair[1];
        }
      };
    {
      py::gil_scoped_release release;
      const int threads = batch_threads(n);
      std::vector<std::thread> pool;
      const py::ssize_t chunk = (n + threads - 1) / threads;
      for (int t = 1; t < threads; ++t) {
        pool.emplace_back(block, std::min(n, t * chunk), std::min(n, (t + 1) * chunk));
      }
      block(0, std::min(n, chunk));
      for (auto & worker : pool) {worker.join();}
    }
    py::dict out;
    out["q"] = q;
    out["det_jd"] = det;
    out["det_jd_raw"] = raw;
    out["omega_deg"] = omega;
    out["dominant_pair"] = pair;
    out["omega_min_deg"] = om_min;
    out["linear_gap"] = gap;
    return out;
  }

  /// Threads of indices_batch for n poses: one per core, each with at least 32768 poses.
  static int batch_threads(py::ssize_t n)
  {
    const int cores = std::max(1u, std::thread::hardware_concurrency());
    return static_cast<int>(std::max<py::ssize_t>(1, std::min<py::ssize_t>(cores, n / 32768)));
  }

  /// Seconds per indices() call, each timed in C++ (steady_clock), in path order.
  Array time_indices(const Array & poses) const
  {
    const auto call = [this](const double * x) {
        const psc::Indices ind = psc::indices(g_, {x[0], x[1], x[2], x[3]});
        return used(ind);
      };
    return time_each(poses, call);
  }

  /// Seconds per call of the legs and the adjugate of dq/dX alone, each timed in C++: what any
  /// method of this closed form computes before the OTS axes and the angles (bench ceiling).
  Array time_legs_adjugate(const Array & poses) const
  {
    const auto call = [this](const double * x) {
        const psc::Adjugate adj = psc::adjugate(psc::leg_rows(g_, {x[0], x[1], x[2], x[3]}).rows);
        return adj.det + sum(adj.columns);
      };
    return time_each(poses, call);
  }

  /// Seconds per call of the least this closed form computes for what the builders' method
  /// outputs (det_jd and the six Omega, nothing else), each timed in C++: the legs, the
  /// adjugate, and Omega_ij = acos(|a_i . a_j| / (|a_i| |a_j|)) with a_i = (theta_dot,
  /// psi_dot) of column i (w_i . w_j needs no sin or cos of theta: ct^2 + st^2 = 1). The bench
  /// ceiling of x10.
  Array time_minimal(const Array & poses) const
  {
    const auto call = [this](const double * x) {
        const psc::Adjugate adj = psc::adjugate(psc::leg_rows(g_, {x[0], x[1], x[2], x[3]}).rows);
        double n[4];
        for (int i = 0; i < 4; ++i) {
          n[i] = std::sqrt(adj.columns[i][2] * adj.columns[i][2] +
            adj.columns[i][3] * adj.columns[i][3]);
        }
        double out = adj.det;
        for (const auto & pair : psc::kPairs) {
          const auto & a = adj.columns[pair[0]];
          const auto & b = adj.columns[pair[1]];
          const double dot = std::fabs(a[2] * b[2] + a[3] * b[3]) / (n[pair[0]] * n[pair[1]]);
          out += std::acos(std::min(1.0, dot));
        }
        return out;
      };
    return time_each(poses, call);
  }

  /// Seconds per call of the timer alone (a call that only adds two of the pose's values): what
  /// every figure timed this way carries on top of its own work.
  Array time_nothing(const Array & poses) const
  {
    return time_each(poses, [](const double * x) {return x[0] + x[3];});
  }

private:
  template<class Rows>
  static double sum(const Rows & rows)
  {
    double out = 0.0;
    for (const auto & row : rows) {
      for (double v : row) {out += v;}
    }
    return out;
  }

  /// Every output of one pose's indices folded into one number, so that the compiler computes
  /// all of them inside the timed call (it would drop what is never read).
  static double used(const psc::Indices & ind)
  {
    double out = ind.det_jd + ind.det_jd_raw + ind.omega_min_deg + ind.linear_gap +
      ind.dominant_pair[0] + ind.dominant_pair[1];
    for (int i = 0; i < 6; ++i) {out += ind.omega_deg[i] + ind.dots[i];}
    for (int i = 0; i < 4; ++i) {out += ind.q[i];}
    return out + sum(ind.w) + sum(ind.v) + sum(ind.x_dots);
  }

  /// Seconds per call of f(the k-th pose's 4 values), each timed in C++ (steady_clock), in path
  /// order; what f returns is kept (volatile) so that the call is not optimised away.
  template<class F>
  static Array time_each(const Array & poses, F f)
  {
    py::ssize_t n = 0;
    const double * p = poses_of(poses, &n);
    Array out({n});
    double * o = out.mutable_data();
    volatile double sink = 0.0;
    py::gil_scoped_release release;
    for (py::ssize_t k = 0; k < n; ++k) {
      const auto t0 = std::chrono::steady_clock::now();
      const double kept = f(p + 4 * k);
      const auto t1 = std::chrono::steady_clock::now();
      sink = sink + kept;
      o[k] = std::chrono::duration<double>(t1 - t0).count();
    }
    return out;
  }

  psc::Geometry g_;
};

class NewtonBaseline
{
public:
  NewtonBaseline(const Array & base, const Array & platform, double tol, int max_iter)
  : newton_(geometry(base, platform), tol, max_iter) {}

  py::tuple indices(double x, double z, double th, double ps)
  {
    const psc::NewtonResult r = newton_.indices({x, z, th, ps});
    return py::make_tuple(r.det_jd, tup(r.omega_deg), r.iterations);
  }

  /// (seconds per call timed in C++, det_jd (N,), omega_deg (N, 6), Newton steps (N,)) along
  /// the path, warm-started from the previous pose.
  py::tuple run(const Array & poses)
  {
    py::ssize_t n = 0;
    const double * p = poses_of(poses, &n);
    Array secs({n}), det({n}), omega({n, py::ssize_t(6)}), steps({n});
    double * s = secs.mutable_data(), * d = det.mutable_data(), * o = omega.mutable_data();
    double * it = steps.mutable_data();
    {
      py::gil_scoped_release release;
      for (py::ssize_t k = 0; k < n; ++k) {
        const auto t0 = std::chrono::steady_clock::now();
        const psc::NewtonResult r = newton_.indices({p[4 * k], p[4 * k + 1], p[4 * k + 2],
              p[4 * k + 3]});
        const auto t1 = std::chrono::steady_clock::now();
        s[k] = std::chrono::duration<double>(t1 - t0).count();
        d[k] = r.det_jd;
        for (int i = 0; i < 6; ++i) {o[6 * k + i] = r.omega_deg[i];}
        it[k] = r.iterations;
      }
    }
    return py::make_tuple(secs, det, omega, steps);
  }

  void reset() {newton_.reset();}

private:
  psc::NewtonBaseline newton_;
};

psc::Transform transform(const Array & rotation, const Array & translation)
{
  if (rotation.size() != 9 || translation.size() != 3) {
    throw std::invalid_argument("a transform needs a 3x3 rotation and 3 translations");
  }
  psc::Transform t;
  for (int i = 0; i < 9; ++i) {
    t.rotation[i] = rotation.data()[i];
  }
  for (int i = 0; i < 3; ++i) {
    t.translation[i] = translation.data()[i];
  }
  return t;
}

class PoseConverter
{
public:
  PoseConverter(
    const Array & base_rotation, const Array & base_translation, const Array & body_rotation,
    const Array & body_translation, double quat_norm_tol)
  : conv_(transform(base_rotation, base_translation), transform(body_rotation, body_translation),
      quat_norm_tol) {}

  /// (error code: 0 none, 1 not finite, 2 quaternion norm; the quaternion's norm; pose (4);
  /// y offset; off-model angle).
  py::tuple convert(
    double px, double py, double pz, double qx, double qy, double qz, double qw) const
  {
    const psc::MeasuredPose m = conv_.convert(px, py, pz, qx, qy, qz, qw);
    if (m.error != psc::PoseError::kNone) {
      return py::make_tuple(static_cast<int>(m.error), m.quaternion_norm, py::none(), 0.0, 0.0);
    }
    return py::make_tuple(0, m.quaternion_norm, tup(m.pose), m.y_offset, m.off_model_rad);
  }

private:
  psc::PoseConverter conv_;
};

/// governor.hpp's Governor; the config is governor/config.py's GovernorConfig as a dict.
class GovernorBinding
{
public:
  GovernorBinding(
    const Array & base, const Array & platform, const py::dict & cfg, const psc::Row4 & q_min,
    const psc::Row4 & q_max)
  : gov_(geometry(base, platform), config(cfg), q_min, q_max) {}

  void start(const psc::Row4 & q, const psc::Pose & pose) {gov_.start(q, pose);}
  bool started() const {return gov_.started();}
  int mode() const {return static_cast<int>(gov_.mode());}

  /// (q (4), mode, reason, deviation_m, r_ref, r_cmd, margin, ref_safe): GovernorOutput's order.
  py::tuple step(
    const psc::Row4 & ref, const py::object & pose_ref, const py::object & q_meas,
    const std::string & hold)
  {
    if (!gov_.started()) {
      throw std::runtime_error("Governor.step before start()");
    }
    psc::Pose pose{};
    psc::Row4 meas{};
    if (!pose_ref.is_none()) {
      pose = pose_ref.cast<psc::Pose>();
    }
    if (!q_meas.is_none()) {
      meas = q_meas.cast<psc::Row4>();
    }
    const psc::GovernorOutput o = gov_.step(
      ref, pose_ref.is_none() ? nullptr : &pose, q_meas.is_none() ? nullptr : &meas, hold);
    return py::make_tuple(
      tup(o.q), static_cast<int>(o.mode), o.reason, o.deviation_m, o.r_ref, o.r_cmd, o.margin,
      o.ref_safe);
  }

private:
  static psc::GovernorConfig config(const py::dict & d)
  {
    psc::GovernorConfig c;
    c.det_jd_limit = d["det_jd_limit"].cast<double>();
    c.pair_limits = d["pair_limits"].cast<std::array<double, 6>>();
    c.max_speed_m_s = d["max_speed_m_s"].cast<double>();
    c.max_accel_m_s2 = d["max_accel_m_s2"].cast<double>();
    c.period_s = d["period_s"].cast<double>();
    c.band = d["band"].cast<double>();
    c.margin_floor = d["margin_floor"].cast<double>();
    c.k_noise = d["k_noise"].cast<double>();
    c.k_clearance = d["k_clearance"].cast<double>();
    c.noise_m = d["noise_m"].cast<double>();
    c.noise_deg = d["noise_deg"].cast<double>();
    c.clearance_sigma_m = d["clearance_sigma_m"].cast<double>();
    c.stroke_margin_m = d["stroke_margin_m"].cast<double>();
    c.reach_m = d["reach_m"].cast<double>();
    c.max_sign_changes_per_s = d["max_sign_changes_per_s"].cast<int>();
    c.fd_step = d["fd_step"].cast<double>();
    c.near_ratio = d["near_ratio"].cast<double>();
    c.max_jump_m = d["max_jump_m"].cast<double>();
    return c;
  }

  psc::Governor gov_;
};

}  // namespace

PYBIND11_MODULE(pr_singularity_core, m)
{
  m.doc() = "Per-sample math of the 3UPS+RPU singularity monitor (C++17, header-only core).";
  m.attr("MAX_TRACK_STEP") = psc::kMaxTrackStep;
  m.attr("SINGULAR_DET") = psc::kSingularDet;
  py::class_<Core>(m, "Core")
  .def(py::init<const Array &, const Array &>(), py::arg("base_points"),
    py::arg("platform_points"))
  .def("indices", &Core::indices)
  .def("inverse", &Core::inverse)
  .def("track", &Core::track, py::arg("start"), py::arg("q"), py::arg("iterations") = 8,
    py::arg("tol_m") = 1e-11)
  .def("escape", &Core::escape)
  .def("polish", &Core::polish, py::arg("candidates"), py::arg("q"), py::arg("iterations"))
  .def("indices_batch", &Core::indices_batch)
  .def_static("batch_threads", &Core::batch_threads)
  .def("time_indices", &Core::time_indices)
  .def("time_legs_adjugate", &Core::time_legs_adjugate)
  .def("time_minimal", &Core::time_minimal)
  .def("time_nothing", &Core::time_nothing);
  py::class_<NewtonBaseline>(m, "NewtonBaseline")
  .def(py::init<const Array &, const Array &, double, int>(), py::arg("base_points"),
    py::arg("platform_points"), py::arg("tol") = 1e-7, py::arg("max_iter") = 30)
  .def("indices", &NewtonBaseline::indices)
  .def("run", &NewtonBaseline::run)
  .def("reset", &NewtonBaseline::reset);
  py::class_<PoseConverter>(m, "PoseConverter")
  .def(py::init<const Array &, const Array &, const Array &, const Array &, double>())
  .def("convert", &PoseConverter::convert);
  py::class_<psc::Approach>(m, "Approach")
  .def(py::init<double, double, double, double>(), py::arg("warn_margin"),
    py::arg("leaving_multiplier") = 1.0, py::arg("velocity_window_s") = 0.1,
    py::arg("prediction_horizon_s") = 0.5)
  .def("update", [](psc::Approach & a, double stamp, double r_det, double r_om, bool stopped) {
      const psc::ApproachResult r = a.update(stamp, r_det, r_om, stopped);
      return py::make_tuple(r.speed_scale, r.time_to_limit_s);
    })
  .def("predicted", &psc::Approach::predicted)
  .def("clear", &psc::Approach::clear)
  .def_property_readonly("scale", &psc::Approach::scale)
  .def_property_readonly("samples", &psc::Approach::samples);
  py::class_<GovernorBinding>(m, "Governor")
  .def(py::init<const Array &, const Array &, const py::dict &, const psc::Row4 &,
    const psc::Row4 &>(), py::arg("base_points"), py::arg("platform_points"), py::arg("config"),
    py::arg("q_min"), py::arg("q_max"))
  .def("start", &GovernorBinding::start)
  .def("step", &GovernorBinding::step, py::arg("q_ref"), py::arg("pose_ref") = py::none(),
    py::arg("q_meas") = py::none(), py::arg("hold") = "")
  .def_property_readonly("started", &GovernorBinding::started)
  .def_property_readonly("mode", &GovernorBinding::mode);
}
