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
The builders' 17 configurations for the tests: this project's synthetic file, and theirs.

test/data/pr4dof_config_params.yaml holds this project's own values in their file format,
numbered as theirs (robot_3ups_rpu 0-8, robot_5p 1-8). With PR4DOF_CONFIG_PARAMS set to their
pr_bringup/config/config_params.yaml the same tests run over their file as well.
"""

from __future__ import annotations

import os
import pathlib

import numpy as np
from pr_singularity_monitor.importers import pr4dof_config
from pr_singularity_monitor.kinematics import Robot

FIXTURE = pathlib.Path(__file__).parent / 'data' / 'pr4dof_config_params.yaml'
SING_FIXTURE = pathlib.Path(__file__).parent / 'data' / 'pr4dof_sing.yaml'
BUILDS = [('robot_3ups_rpu', n) for n in range(9)] + [('robot_5p', n) for n in range(1, 9)]
"""The 17 configurations of their file (and of ours), by robot and number."""


def config_files() -> list[pathlib.Path]:
    """Ours, and theirs when PR4DOF_CONFIG_PARAMS points at it."""
    theirs = os.environ.get('PR4DOF_CONFIG_PARAMS')
    return [FIXTURE] + ([pathlib.Path(theirs)] if theirs else [])


def all_builds() -> list[tuple[pathlib.Path, str, int]]:
    """(file, robot, config) of every configuration in every file."""
    out = []
    for path in config_files():
        data = pr4dof_config.read_config_file(path)
        out += [(path, robot, n) for robot, nums in pr4dof_config.robots(data).items()
                for n in nums]
    return out


def vector(path: pathlib.Path, robot: str, config: int) -> np.ndarray:
    """Their robot_config_params 11-vector of one configuration."""
    data = pr4dof_config.read_config_file(path)
    return np.array(data[robot]['geometry'][config], dtype=float)


def is_mirror_build(p: np.ndarray) -> bool:
    """R2 = R3, beta_FB = beta_FC, Rm2 = Rm3, beta_MB = beta_MC: limbs 2 and 3 mirror."""
    return bool(p[1] == p[2] and p[4] == p[5] and p[7] == p[8] and p[9] == p[10])


def reachable(robot: Robot, n: int, seed: int, psi: float | None = None,
              theta: float | None = None) -> np.ndarray:
    """Draw n random poses inside the strokes and z_min (psi and theta fixed when given)."""
    rng = np.random.default_rng(seed)
    g = robot.geometry
    cand = np.column_stack([rng.uniform(-0.3, 0.3, 20000), rng.uniform(0.3, 1.3, 20000),
                            rng.uniform(-0.8, 0.8, 20000), rng.uniform(-1.0, 1.0, 20000)])
    if psi is not None:
        cand[:, 3] = psi
    if theta is not None:
        cand[:, 2] = theta
    q = robot.inverse(cand)
    ok = (np.all((q >= np.array(g.q_min)) & (q <= np.array(g.q_max)), axis=1)
          & (cand[:, 1] >= g.z_min))
    assert ok.sum() >= n, f'{g.name}: only {ok.sum()} reachable poses'
    return cand[ok][:n]
