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
// Example consumer of pr_singularity_core: what a C++ node's callback does per sample.
// Usage: singularity_example [x z theta psi]  (m, m, rad, rad; default: the home pose).
// Prints the indices of the pose, then tracks the branch along a small move of the actuators.
#include <cstdio>
#include <cstdlib>

#include "pr_singularity_core/pr_singularity_core.hpp"

int main(int argc, char ** argv)
{
  namespace psc = pr_singularity_core;
  const psc::Geometry geometry = psc::Geometry::table1();
  psc::Pose pose{0.0, 0.70, 0.0, 0.0};
  if (argc == 5) {
    for (int k = 0; k < 4; ++k) {
      pose[k] = std::strtod(argv[k + 1], nullptr);
    }
  }
  const psc::Indices ind = psc::indices(geometry, pose);
  std::printf("det_jd %.9f omega_min_deg %.6f pair %d%d\n", ind.det_jd, ind.omega_min_deg,
    ind.dominant_pair[0], ind.dominant_pair[1]);
  // encoders move 1 mm: the forward kinematics on the same branch, warm-started from pose
  psc::Row4 q = ind.q;
  for (double & qi : q) {
    qi += 1e-3;
  }
  const psc::Tracked t = psc::track(geometry, pose, q);
  const psc::Escape e = psc::escape(geometry, t.pose, 0.015, 1.8);
  std::printf("tracked x %.6f z %.6f residual %.3g m; escape_q %.4f %.4f %.4f %.4f\n",
    t.pose[0], t.pose[1], t.residual_m, e.escape_q[0], e.escape_q[1], e.escape_q[2],
    e.escape_q[3]);
  return t.residual_m < 1e-9 ? 0 : 1;
}
