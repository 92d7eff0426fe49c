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

"""The constraint equations: eq. (15) as printed in the paper, and the geometry file."""

from __future__ import annotations

import math
import pathlib

from conftest import random_poses
import numpy as np
from pr_singularity_monitor.kinematics import Geometry, GeometryError, Robot
import pytest
import yaml


def paper_eq15(g: Geometry, pose: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Eq. (15) term by term with the coefficient definitions printed under it."""
    xm, zm, th, ps = pose
    ct, st, cp, sp = math.cos(th), math.sin(th), math.cos(ps), math.sin(ps)
    cfb, sfb = math.cos(g.beta_FB), math.sin(g.beta_FB)
    cfc, sfc = math.cos(g.beta_FC), math.sin(g.beta_FC)
    cmb, smb = math.cos(g.beta_MB), math.sin(g.beta_MB)
    cmc, smc = math.cos(g.beta_MC), math.sin(g.beta_MC)
    a1, a2 = 2 * g.R1 * g.Rm1, -g.R1 ** 2 - g.Rm1 ** 2
    b1, b2 = 2 * g.R2 * g.Rm2 * cfb * smb, 2 * g.R2 * g.Rm2 * cfb * cmb
    b3, b4 = 2 * g.Rm2 * smb, 2 * g.R2 * g.Rm2 * sfb * cmb
    b5, b6 = 2 * g.Rm2 * cmb, 2 * g.R2 * g.Rm2 * sfb * smb
    b7, b8 = 2 * g.R2 * cfb, -g.R2 ** 2 - g.Rm2 ** 2
    c1, c2 = 2 * g.R3 * g.Rm3 * cfc * smc, 2 * g.R3 * g.Rm3 * cfc * cmc
    c3, c4 = 2 * g.Rm3 * smc, 2 * g.R3 * g.Rm3 * sfc * cmc
    c5, c6 = 2 * g.Rm3 * cmc, 2 * g.R3 * g.Rm3 * sfc * smc
    c7, c8 = 2 * g.R3 * cfc, -g.R3 ** 2 - g.Rm3 ** 2
    q13, q23, q33, q42 = q
    return np.array([
        q13 ** 2 + a1 * ct * cp + 2 * g.Rm1 * ct * cp * xm - 2 * g.Rm1 * st * cp * zm
        - 2 * g.R1 * xm - xm ** 2 - zm ** 2 + a2,
        q23 ** 2 - b1 * ct * sp + b2 * ct * cp + b3 * ct * sp * xm + b4 * sp - b3 * st * sp * zm
        - b5 * ct * cp * xm + b6 * cp + b5 * st * cp * zm + b7 * xm - xm ** 2 - zm ** 2 + b8,
        q33 ** 2 + c1 * ct * sp + c2 * ct * cp - c3 * ct * sp * xm - c4 * sp - c5 * ct * cp * xm
        + c6 * cp + c3 * st * sp * zm + c5 * st * cp * zm + c7 * xm - xm ** 2 - zm ** 2 + c8,
        q42 ** 2 - g.ds ** 2 + 2 * g.ds * xm - xm ** 2 - zm ** 2,
    ])


def test_residual_is_eq15_of_the_paper(robot: Robot) -> None:
    poses = random_poses(100, seed=1)
    rng = np.random.default_rng(2)
    q = rng.uniform(0.5, 1.0, (100, 4))
    ours = robot.residual(poses, q)
    for k in range(100):
        np.testing.assert_allclose(ours[k], paper_eq15(robot.geometry, poses[k], q[k]),
                                   rtol=0, atol=1e-12)


def test_inverse_kinematics_zeroes_the_residual(robot: Robot, poses: np.ndarray) -> None:
    q = robot.inverse(poses)
    assert q.shape == (len(poses), 4)
    np.testing.assert_allclose(robot.residual(poses, q), 0.0, atol=1e-12)
    for k in range(5):
        np.testing.assert_allclose(paper_eq15(robot.geometry, poses[k], q[k]), 0.0, atol=1e-12)


def test_default_geometry_is_table1() -> None:
    g = Geometry.default()
    assert (g.R1, g.R2, g.R3, g.ds, g.Rm1, g.Rm2, g.Rm3) == (0.4, 0.4, 0.4, 0.15, 0.3, 0.3, 0.3)
    np.testing.assert_allclose(np.degrees([g.beta_FB, g.beta_FC, g.beta_MB, g.beta_MC]),
                               [90, 45, 50, 90])


def shipped_geometry() -> dict:
    import pr_singularity_monitor.kinematics as kin
    return yaml.safe_load((pathlib.Path(kin.__file__).parent / 'geometry.yaml').read_text())


def test_geometry_file_of_another_build(tmp_path: pathlib.Path) -> None:
    data = shipped_geometry()
    data['base']['R1'] = 0.45
    data['platform']['beta_MB_deg'] = 40.0
    path = tmp_path / 'other.yaml'
    path.write_text(yaml.safe_dump(data))
    other = Robot.from_yaml(path)
    assert other.geometry.R1 == 0.45
    pose = np.array([0.05, 0.7, 0.1, 0.2])
    assert not np.allclose(other.inverse(pose), Robot.default().inverse(pose))
    np.testing.assert_allclose(other.residual(pose, other.inverse(pose)), 0.0, atol=1e-12)
    np.testing.assert_allclose(
        other.residual(pose, [0.8, 0.8, 0.8, 0.8])[0],
        paper_eq15(other.geometry, pose, np.array([0.8, 0.8, 0.8, 0.8])), atol=1e-12)


@pytest.mark.parametrize(('edit', 'match'), [
    (lambda d: d['base'].pop('R2'), 'R2'),
    (lambda d: d['base'].update(R1=float('nan')), 'not finite'),
    (lambda d: d['platform'].update(Rm1=-0.3), 'must be > 0'),
    (lambda d: d['base'].update(ds='wide'), 'non-numeric'),
    (lambda d: d['limits'].update(q_min=[0.9, 0.5, 0.5, 0.5], q_max=[0.8, 1, 1, 1]), 'stroke'),
    (lambda d: d['limits'].update(q_min=[0.5, 0.5]), '4 values'),
])
def test_bad_geometry_file_is_refused(tmp_path: pathlib.Path, edit, match: str) -> None:
    data = shipped_geometry()
    edit(data)
    path = tmp_path / 'bad.yaml'
    path.write_text(yaml.safe_dump(data))
    with pytest.raises(GeometryError, match=match):
        Robot.from_yaml(path)


def test_unreadable_geometry_file(tmp_path: pathlib.Path) -> None:
    with pytest.raises(GeometryError, match='cannot read'):
        Robot.from_yaml(tmp_path / 'missing.yaml')
    (tmp_path / 'broken.yaml').write_text('base: [1, 2\n')
    with pytest.raises(GeometryError, match='not valid YAML'):
        Robot.from_yaml(tmp_path / 'broken.yaml')
    (tmp_path / 'list.yaml').write_text('- 1\n- 2\n')
    with pytest.raises(GeometryError, match='mapping'):
        Robot.from_yaml(tmp_path / 'list.yaml')


def test_reachability(robot: Robot) -> None:
    inside = np.array([0.05, 0.7, 0.1, 0.2])
    assert robot.reachable(inside).tolist() == [True]
    assert robot.workspace_violations(inside) == [[]]
    low = np.array([0.05, 0.01, 0.1, 0.2])
    far = np.array([0.05, 1.6, 0.0, 0.0])
    nan = np.array([np.nan, 0.7, 0.0, 0.0])
    assert robot.reachable(np.stack([low, far, nan])).tolist() == [False, False, False]
    broken = robot.workspace_violations(np.stack([low, far, nan]))
    assert any('z_m' in b for b in broken[0])
    assert any('outside stroke' in b for b in broken[1])
    assert broken[2] == ['pose is not finite']
