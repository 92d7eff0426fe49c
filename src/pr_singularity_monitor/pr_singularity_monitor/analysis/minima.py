# Copyright 2026 pr-singularity-monitor maintainers
#
# Licensed under the Apache License, Version 2.0 (the "License");
# you may not use this file except in compliance with the License.
# You may obtain a copy of the License at
#
#     http://www.apache.org/licenses/LICENSE-2.0
#
# Unless required by applicable law or agreed to in writing, software
# distributed under the License is distributed on an "AS IS" BASIS,
# WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
# See the License for the specific language governing permissions and
# limitations under the License.

"""Per-trajectory minima for the calibration protocol, from an Analysis."""

from __future__ import annotations

import numpy as np

from .analyze import Analysis
from .calibration import TrajectoryMinima


def trajectory_minima(a: Analysis) -> TrajectoryMinima:
    """Minima over the samples before any loss of control, and the values at the last of them."""
    n = a.valid
    det = np.abs(a.measured.det_jd[:n])
    om = a.measured.omega_min_deg[:n]
    k = int(np.argmin(om))
    execution = a.recording.execution or {}
    completed = execution.get('result', 'complete') != 'stopped'
    return TrajectoryMinima(
        name=a.recording.name, det_jd_min=float(det.min()), omega_min_deg=float(om[k]),
        dominant_pair=(int(a.measured.dominant_pair[k, 0]), int(a.measured.dominant_pair[k, 1])),
        completed=completed, stopped_at_sample=execution.get('stopped_at_sample'),
        det_jd_end=float(det[-1]), omega_end_deg=float(om[-1]),
    )
