// Copyright 2026 pr-singularity-monitor maintainers
// SPDX-License-Identifier: Apache-2.0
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
#include "pr_singularity_core/newton_baseline.hpp"
