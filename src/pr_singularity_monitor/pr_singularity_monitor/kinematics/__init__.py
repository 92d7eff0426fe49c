# Copyright 2026 pr-singularity-monitor maintainers
# SPDX-License-Identifier: Apache-2.0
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
