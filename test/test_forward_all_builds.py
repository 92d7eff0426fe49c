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
Forward kinematics on every build: all solutions, psi = 0 on the symmetric 5P builds included.

For each of the 17 configurations (ours; theirs too with PR4DOF_CONFIG_PARAMS), at poses with
psi = 0 (theta = 0 and not) and a generic one, the complete solution set is held against an
oracle independent of our kinematics: damped Newton from many seeds over the whole
configuration space on the port of their inverse kinematics and ForwardJacobian
(test/pr4dof_port.py). Also: every solution reproduces q, the pose itself is found, and the
set is closed under the build's symmetries (z -> -z with theta -> -theta always; psi -> -psi
on a build whose limbs 2 and 3 mirror each other, at q23 = q33).
"""

from __future__ import annotations

import pathlib

import numpy as np
import pr4dof_builds as builds
import pr4dof_port as port
from pr_singularity_monitor.cli import main
from pr_singularity_monitor.importers import pr4dof_config
from pr_singularity_monitor.kinematics import Robot
import pytest

SEEDS = 300


def _found(pose: np.ndarray, poses: np.ndarray, tol: float) -> bool:
    return any(port._distance(pose, p) < tol for p in poses)


def test_the_fixture_has_the_17_configurations_numbered_as_theirs() -> None:
    data = pr4dof_config.read_config_file(builds.FIXTURE)
    listed = [(robot, n) for robot, nums in pr4dof_config.robots(data).items() for n in nums]
    assert listed == builds.BUILDS
    mirrors = [n for robot, n in builds.BUILDS if robot == 'robot_5p'
               and builds.is_mirror_build(builds.vector(builds.FIXTURE, robot, n))]
    assert mirrors == [1, 2, 5, 6, 7]


@pytest.mark.parametrize(('path', 'robot', 'config'), builds.all_builds(),
                         ids=lambda v: v.name if isinstance(v, pathlib.Path) else str(v))
def test_forward_finds_the_complete_solution_set(path: pathlib.Path, robot: str,
                                                 config: int) -> None:
    p = builds.vector(path, robot, config)
    rob = Robot(pr4dof_config.import_geometry(path, robot, config))
    poses = np.vstack([builds.reachable(rob, 1, config, psi=0.0),
                       builds.reachable(rob, 1, config + 50, psi=0.0, theta=0.0),
                       builds.reachable(rob, 1, config + 100)])
    rng = np.random.default_rng(config)
    mirror = builds.is_mirror_build(p)
    for pose in poses:
        q = rob.inverse(pose)[0]
        sol = rob.forward(q)
        where = f'{path.name} {robot} {config} pose {np.round(pose, 4).tolist()}'
        assert sol.reason == '', where
        assert _found(pose, sol.poses, 1e-7), f'{where}: the pose itself is missing'
        np.testing.assert_allclose(np.linalg.norm(port.legs(sol.poses, p), axis=-1),
                                   np.repeat(q[None], len(sol.poses), 0), atol=1e-9,
                                   err_msg=where)
        seeds = np.column_stack([rng.uniform(-1.0, 1.0, SEEDS), rng.uniform(-1.6, 1.6, SEEDS),
                                 rng.uniform(-np.pi, np.pi, SEEDS),
                                 rng.uniform(-np.pi, np.pi, SEEDS)])
        oracle = port.forward_newton(q, p, seeds)
        missed = [o for o in oracle if not _found(o, sol.poses, 1e-6)]
        assert not missed, f'{where}: {len(missed)} of {len(oracle)} oracle solutions missed'
        assert len(sol.poses) >= len(oracle) >= 4, where
        for x, z, th, ps in sol.poses:
            assert _found(np.array([x, -z, -th, ps]), sol.poses, 1e-7), where
            if mirror and pose[3] == 0.0:
                assert _found(np.array([x, z, th, -ps]), sol.poses, 1e-7), where


def test_fk_command_at_psi_zero_on_a_symmetric_5p_build(tmp_path, capsys) -> None:
    geometry = tmp_path / 'g.yaml'
    assert main(['import-geometry', str(builds.FIXTURE), '--robot', 'robot_5p', '--config', '1',
                 '--out', str(geometry)]) == 0
    capsys.readouterr()
    assert main(['fk', '--pose', '0.02', '0.95', '5', '0', '--geometry', str(geometry)]) == 0
    out = capsys.readouterr().out
    assert '0 real solutions' not in out and '8 real solutions' in out
