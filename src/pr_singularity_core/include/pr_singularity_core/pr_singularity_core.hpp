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
// pr_singularity_core: the per-sample math of the 3UPS+RPU singularity monitor, header-only
// C++17, standard library only. Include this header and link the CMake target
// pr_singularity_core::pr_singularity_core (an INTERFACE target: include path and C++17).
#pragma once

#include "pr_singularity_core/geometry.hpp"
#include "pr_singularity_core/kinematics.hpp"
#include "pr_singularity_core/indices.hpp"
#include "pr_singularity_core/track.hpp"
#include "pr_singularity_core/polish.hpp"
#include "pr_singularity_core/escape.hpp"
#include "pr_singularity_core/pose.hpp"
#include "pr_singularity_core/approach.hpp"
#include "pr_singularity_core/governor.hpp"
#include "pr_singularity_core/newton_baseline.hpp"
