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

"""Kinematics of the 3UPS+RPU parallel robot: pure numpy, no ROS (paper secs. 2-3)."""

from .geometry import Geometry, GeometryError
from .indices import (AC_LINEAR_GAP_TOL, AC_OMEGA_TOL_DEG, Classification, classify, Indices,
                      PAPER_DET_JD_LIMIT, PAPER_OMEGA_LIMIT_DEG, TYPE2_DET_TOL)
from .robot import ACTUATORS, as_poses, ForwardSolutions, Robot
from .rotation import (
    angles_from_matrix,
    angles_from_quaternion,
    angular_velocity,
    matrix_from_quaternion,
    quaternion_from_angles,
    rotation,
)
from .screws import PAIR_LABELS, PAIRS

__all__ = [
    'ACTUATORS', 'ForwardSolutions', 'AC_LINEAR_GAP_TOL', 'AC_OMEGA_TOL_DEG', 'PAPER_DET_JD_LIMIT',
    'PAPER_OMEGA_LIMIT_DEG',
    'PAIRS', 'PAIR_LABELS', 'TYPE2_DET_TOL', 'Classification', 'Geometry', 'GeometryError',
    'Indices', 'Robot', 'angles_from_matrix', 'angles_from_quaternion', 'angular_velocity',
    'as_poses', 'classify', 'matrix_from_quaternion', 'quaternion_from_angles', 'rotation',
]
