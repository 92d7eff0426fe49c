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

"""
Configuration of the per-sample monitor.

Limits, input tolerances, stamp policy, timeouts and the pose source. Checked on construction,
so that a node refuses bad parameters before it publishes anything.
"""

from __future__ import annotations

import dataclasses
import math

from .approach import ApproachConfig
from .arithmetic import CORES
from .decision import Limits, LimitsError
from .floats import Pose
from .pose_input import Transform
from .stamps import StampPolicy

POSE_SOURCES = ('both', 'mocap', 'encoders')


@dataclasses.dataclass(frozen=True)
class InputTolerances:
    """How far a measurement may stray from the robot's model before it is rejected."""

    y_offset_max_m: float = 0.01        # |y| of O_m; the RPU limb keeps y_m = 0
    off_model_max_deg: float = 3.0      # rotation outside Ry(theta) Rz(psi)
    ik_residual_max_m: float = 0.01     # max |q_IK(pose) - q_encoders|

    def __post_init__(self) -> None:
        for field in dataclasses.fields(self):
            value = getattr(self, field.name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise LimitsError(f'{field.name} must be a finite number > 0, got {value!r}')


@dataclasses.dataclass(frozen=True)
class CoreConfig:
    limits: Limits = Limits()
    tolerances: InputTolerances = InputTolerances()
    stamps: StampPolicy = StampPolicy()
    pose_timeout_s: float = 0.05
    joint_timeout_s: float = 0.05
    reset_window_s: float = 0.2
    pose_source: str = 'both'
    joint_names: tuple[str, ...] = ('q13', 'q23', 'q33', 'q42')
    mocap_frame_id: str = ''
    mocap_to_base: Transform = Transform.identity()
    body_to_platform: Transform = Transform.identity()
    branch_tolerance_m: float = 0.02
    branch_tolerance_deg: float = 5.0
    initial_pose: Pose = (0.0, 0.70, 0.0, 0.0)
    assembly_mode: int = 0
    approach: ApproachConfig = ApproachConfig()
    max_repeated_poses: int = 0          # 0: off (stamps show a frozen source)
    max_actuator_speed_m_s: float = 0.5  # a faster joint step is a glitch (docs/fail-safety.md)
    core: str = CORES[0]                 # per-sample arithmetic: 'compiled' or 'python'

    def __post_init__(self) -> None:
        if self.pose_source not in POSE_SOURCES:
            raise ValueError(f"pose_source must be one of {', '.join(POSE_SOURCES)}, "
                             f'got {self.pose_source!r}')
        names = list(self.joint_names)
        if len(names) != 4 or len(set(names)) != 4 or not all(names):
            raise ValueError(f'joint_names needs 4 distinct non-empty names, got {names}')
        if len(self.initial_pose) != 4 or not all(map(math.isfinite, self.initial_pose)):
            raise ValueError(f'initial_pose needs 4 finite numbers, got {list(self.initial_pose)}')
        if not 0 <= self.max_repeated_poses:
            raise ValueError(f'max_repeated_poses must be >= 0, got {self.max_repeated_poses}')
        if not (math.isfinite(self.max_actuator_speed_m_s) and self.max_actuator_speed_m_s > 0):
            raise ValueError(f'max_actuator_speed_m_s must be > 0, got '
                             f'{self.max_actuator_speed_m_s}')
        if self.core not in CORES:
            raise ValueError(f"core must be one of {', '.join(CORES)}, got {self.core!r}")
        if self.assembly_mode not in (-1, 0, 1):
            raise ValueError(f'assembly_mode must be -1, 0 or 1, got {self.assembly_mode}')
