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
An ideal robot's recording: exact poses and encoder lengths, no noise, no clearance.

Used by the tests where exact values must be known (the shipped bags come from sim.physical).
SYNTHETIC data.
"""

from __future__ import annotations

import pathlib

import numpy as np

from ..bagio import joint_state_message, JOINT_STATE_TYPE, pose_message, POSE_TYPE, write_bag
from ..kinematics import quaternion_from_angles, Robot

POSE_PERIOD_NS = 8_333_333       # 120 Hz mocap
JOINT_PERIOD_NS = 10_000_000     # 100 Hz encoders
T0_NS = 1_700_000_000_000_000_000


def out_and_back(a: np.ndarray, b: np.ndarray, n: int) -> np.ndarray:
    """Return n poses from a to b and back to a (n odd gives b as the middle sample)."""
    s = 1.0 - np.abs(np.linspace(-1.0, 1.0, n))
    return a + s[:, None] * (b - a)


def trajectory_bag(path: pathlib.Path, robot: Robot, poses: np.ndarray) -> pathlib.Path:
    """Poses at 120 Hz on /mocap/platform/pose; encoders (IK, sample-and-hold) at 100 Hz."""
    t_pose = T0_NS + 5 * JOINT_PERIOD_NS + np.arange(len(poses)) * POSE_PERIOD_NS
    t_joint = np.arange(T0_NS, t_pose[-1] + JOINT_PERIOD_NS, JOINT_PERIOD_NS)
    q = robot.inverse(poses)
    messages = []
    for t, x in zip(t_pose, poses):
        quat = quaternion_from_angles(x[2], x[3])
        messages.append((int(t), '/mocap/platform/pose', POSE_TYPE,
                         pose_message(int(t), 'mocap', (x[0], 0.0, x[1]), quat)))
    for t in t_joint:
        k = int(np.clip(np.searchsorted(t_pose, t), 0, len(poses) - 1))
        messages.append((int(t), '/joint_states', JOINT_STATE_TYPE,
                         joint_state_message(int(t), ['q13', 'q23', 'q33', 'q42'], q[k])))
    messages.sort(key=lambda m: m[0])
    write_bag(path, messages)
    return path
