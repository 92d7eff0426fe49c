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
The builders' robot configurations: import-geometry, ds = 0, and our indices against theirs.

Our indices are held against a port of their online formulas (test/pr4dof_port.py) for every
configuration.

The configurations come from test/data/pr4dof_config_params.yaml (this project's own values in
their file format). Set PR4DOF_CONFIG_PARAMS to their pr_bringup/config/config_params.yaml to
run the same comparison over their 17 configurations as well.
"""

from __future__ import annotations

import math
import os
import pathlib

import numpy as np
import pr4dof_port as port
from pr_singularity_monitor.cli import main
from pr_singularity_monitor.importers import pr4dof_config
from pr_singularity_monitor.kinematics import Geometry, GeometryError, Robot
import pytest
import yaml

FIXTURE = pathlib.Path(__file__).parent / 'data' / 'pr4dof_config_params.yaml'
POSES_PER_CONFIG = 200


def _config_files() -> list[pathlib.Path]:
    files = [FIXTURE]
    theirs = os.environ.get('PR4DOF_CONFIG_PARAMS')
    if theirs:
        files.append(pathlib.Path(theirs))
    return files


def _all_configs() -> list[tuple[pathlib.Path, str, int]]:
    out = []
    for path in _config_files():
        data = pr4dof_config.read_config_file(path)
        out += [(path, robot, n) for robot, nums in pr4dof_config.robots(data).items()
                for n in nums]
    return out


def reachable_poses(robot: Robot, n: int, seed: int) -> np.ndarray:
    """Draw n random poses inside the strokes, z_min and |theta| < 57 deg, |psi| < 80 deg."""
    rng = np.random.default_rng(seed)
    g = robot.geometry
    found: list[np.ndarray] = []
    total = 0
    for _ in range(20):
        cand = np.column_stack([rng.uniform(-0.45, 0.45, 20000), rng.uniform(0.2, 1.4, 20000),
                                rng.uniform(-1.0, 1.0, 20000), rng.uniform(-1.4, 1.4, 20000)])
        q = robot.inverse(cand)
        ok = (np.all((q >= np.array(g.q_min)) & (q <= np.array(g.q_max)), axis=1)
              & (cand[:, 1] >= g.z_min))
        found.append(cand[ok])
        total += int(ok.sum())
        if total >= n:
            break
    poses = np.vstack(found)[:n]
    assert len(poses) == n, f'{g.name}: only {len(poses)} reachable poses found'
    return poses


def test_fixture_covers_both_layouts_and_ds_zero() -> None:
    data = pr4dof_config.read_config_file(FIXTURE)
    assert set(pr4dof_config.robots(data)) == {'robot_3ups_rpu', 'robot_5p'}
    ds = [v[3] for entry in data.values() for v in entry['geometry'].values()]
    assert 0.0 in ds


@pytest.mark.parametrize('seed', [0])
def test_indices_match_port_of_their_formulas_on_every_config(seed: int) -> None:
    """|dOmega| <= 1e-6 deg and det_jd relative <= 1e-9 against ForwardJacobian / EqOTS."""
    configs = _all_configs()
    assert len(configs) >= 7
    for k, (path, name, n) in enumerate(configs):
        data = pr4dof_config.read_config_file(path)
        params = np.array(data[name]['geometry'][n], dtype=float)
        robot = Robot(pr4dof_config.import_geometry(path, name, n))
        poses = reachable_poses(robot, POSES_PER_CONFIG, seed + k)
        ours = robot.indices(poses)
        det = np.linalg.det(port.forward_jacobian(poses, params))
        omega, converged = port.ang_ots_deg(poses, params)
        where = f'{path.name} {name} config {n}'
        assert converged.all(), f'{where}: their Newton did not converge'
        np.testing.assert_allclose(ours.det_jd, det, rtol=1e-9, atol=0.0, err_msg=where)
        assert np.max(np.abs(ours.omega_deg - omega)) <= 1e-6, where
        # The port's leg lengths are their inverse kinematics (pr_model.cpp:43-57).
        np.testing.assert_allclose(ours.q, np.linalg.norm(port.legs(poses, params), axis=-1),
                                   rtol=1e-12, err_msg=where)


def test_port_is_not_blind_to_a_wrong_parameter() -> None:
    """The comparison can fail: beta_MB off by 0.01 rad moves det_jd and Omega visibly."""
    path, name, n = FIXTURE, 'robot_5p', 3
    data = pr4dof_config.read_config_file(path)
    params = np.array(data[name]['geometry'][n], dtype=float)
    robot = Robot(pr4dof_config.import_geometry(path, name, n))
    poses = reachable_poses(robot, 50, 7)
    wrong = params.copy()
    wrong[9] += 0.01
    det = np.linalg.det(port.forward_jacobian(poses, wrong))
    omega, _ = port.ang_ots_deg(poses, wrong)
    ours = robot.indices(poses)
    assert np.max(np.abs(ours.det_jd - det) / np.abs(det)) > 1e-4
    assert np.max(np.abs(ours.omega_deg - omega)) > 1e-3


def test_ds_zero_loads_and_the_math_holds() -> None:
    g = pr4dof_config.import_geometry(FIXTURE, 'robot_3ups_rpu', 0)
    assert g.ds == 0.0
    assert np.allclose(g.base_points[3], 0.0)
    robot = Robot(g)
    poses = reachable_poses(robot, 20, 3)
    ind = robot.indices(poses)
    assert np.all(np.isfinite(ind.det_jd)) and np.all(np.isfinite(ind.omega_deg))
    # Limb 4 with D0 at O_f: q42 = hypot(x_m, z_m).
    np.testing.assert_allclose(ind.q[:, 3], np.hypot(poses[:, 0], poses[:, 1]), rtol=1e-12)
    for pose, q in zip(poses[:5], ind.q[:5]):
        sols = robot.forward(q)
        assert sols.reason == ''
        err = np.min(np.max(np.abs(sols.poses - pose), axis=1))
        assert err < 1e-7, f'forward kinematics misses {pose} at ds = 0'
    with pytest.raises(GeometryError, match='ds must be >= 0'):
        pr4dof_config.geometry_from_vector([0.4, 0.4, 0.4, -0.01, 1.5, 0.7, 0.3, 0.3, 0.3, 0.8,
                                            1.5])


def test_vector_order_is_theirs() -> None:
    vec = [0.41, 0.42, 0.43, 0.0, 0.5, 0.6, 0.31, 0.32, 0.33, 0.7, 0.8]
    g = pr4dof_config.geometry_from_vector(vec)
    assert (g.R1, g.R2, g.R3, g.ds, g.beta_FB, g.beta_FC) == tuple(vec[:6])
    assert (g.Rm1, g.Rm2, g.Rm3, g.beta_MB, g.beta_MC) == tuple(vec[6:])
    assert g.q_min == Geometry.default().q_min
    with pytest.raises(GeometryError, match='needs 11 values'):
        pr4dof_config.geometry_from_vector(vec[:10])


def test_import_geometry_command_writes_a_usable_file(tmp_path: pathlib.Path,
                                                      capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / 'g.yaml'
    assert main(['import-geometry', str(FIXTURE), '--robot', 'robot_5p', '--config', '3',
                 '--out', str(out)]) == 0
    loaded = Geometry.from_yaml(out)
    vec = yaml.safe_load(FIXTURE.read_text())['robot_5p']['geometry'][3]
    for key, value in zip(pr4dof_config.VECTOR_ORDER, vec):
        assert getattr(loaded, key) == pytest.approx(value, abs=1e-9), key
    assert loaded.q_min == (0.78, 0.78, 0.78, 0.70)
    assert loaded.q_max == (1.16, 1.16, 1.16, 1.09)
    capsys.readouterr()
    assert main(['indices', '--pose', '0', '0.95', '5', '0', '--geometry', str(out),
                 '--json']) == 0
    assert '"det_jd"' in capsys.readouterr().out


@pytest.mark.parametrize(('robot', 'config', 'match'), [
    ('robot_9p', '1', "no robot 'robot_9p'"),
    ('robot_5p', '0', 'robot_5p has no config 0'),
])
def test_unknown_robot_or_config_is_one_line_exit_2(
        tmp_path: pathlib.Path, capsys: pytest.CaptureFixture[str], robot: str, config: str,
        match: str) -> None:
    out = tmp_path / 'g.yaml'
    code = main(['import-geometry', str(FIXTURE), '--robot', robot, '--config', config,
                 '--out', str(out)])
    err = capsys.readouterr().err
    assert code == 2 and not out.exists()
    assert match in err and len(err.strip().splitlines()) == 1
    assert 'robot_3ups_rpu configs 0 1 2 3 4 5 6 7 8; robot_5p configs 1 2 3 4 5 6 7 8' in err


def test_home_pose_of_a_symmetric_build_has_o14_zero() -> None:
    """R2 = R3, beta_FB = beta_FC, beta_MB = beta_MC: Omega_14 = 0 at psi = 0, det_jd not."""
    robot = Robot(pr4dof_config.import_geometry(FIXTURE, 'robot_5p', 1))
    ind = robot.indices([[0.0, 0.95, math.radians(5.0), 0.0], [0.05, 0.9, -0.2, 0.0]])
    assert np.all(ind.omega_deg[:, 2] < 1e-6)
    assert np.all(np.abs(ind.det_jd) > 1e-3)


def test_det_jd_is_in_square_metres() -> None:
    """
    Check that doubling every length of a build (and the pose's x, z) multiplies det_jd by 4.

    It has a unit (m^2), so a det_jd limit belongs to one build; Omega does not change.
    """
    g = Geometry.default()
    big = pr4dof_config.geometry_from_vector(
        [2 * g.R1, 2 * g.R2, 2 * g.R3, 2 * g.ds, g.beta_FB, g.beta_FC, 2 * g.Rm1, 2 * g.Rm2,
         2 * g.Rm3, g.beta_MB, g.beta_MC], q_min=[0.9] * 4, q_max=[2.2] * 4)
    pose = np.array([0.1, 0.7, 0.2, -0.1])
    small_ind = Robot(g).indices(pose)
    big_ind = Robot(big).indices(pose * np.array([2.0, 2.0, 1.0, 1.0]))
    assert big_ind.det_jd[0] / small_ind.det_jd[0] == pytest.approx(4.0, rel=1e-12)
    np.testing.assert_allclose(big_ind.omega_deg, small_ind.omega_deg, atol=1e-9)


@pytest.mark.parametrize(('text', 'match'), [
    ('robot_5p:\n  geometry:\n    1: [0.5, 0.45]\n  q_lim: {min: [0.8, 0.8, 0.8, 0.7], '
     'max: [1.1, 1.1, 1.1, 1.0]}\n', 'needs 11 values'),
    ('robot_5p:\n  geometry:\n    1: [0.5, 0.45, 0.45, 0.15, 1.2, 1.2, 0.3, 0.3, 0.3, 0.17, '
     '0.17]\n', 'no q_lim'),
    ('robot_5p:\n  geometry:\n    one: [0.5]\n', 'is not a number'),
    ('robot_5p:\n  geometry:\n    1: [0.5, 0.45, 0.45, 0.15, 1.2, 1.2, 0.3, 0.3, 0.3, 0.17, '
     '0.17]\n  q_lim: {min: [0.8, 0.8, 0.8], max: [1.1, 1.1, 1.1]}\n', 'q_min and q_max need 4'),
    ('robot_5p: [1, 2\n', 'not valid YAML'),
    ('- 1\n- 2\n', 'not a mapping'),
])
def test_malformed_config_files_are_one_line_exit_2(tmp_path, capsys, text: str,
                                                    match: str) -> None:
    path = tmp_path / 'config_params.yaml'
    path.write_text(text)
    out = tmp_path / 'g.yaml'
    code = main(['import-geometry', str(path), '--robot', 'robot_5p', '--config', '1', '--out',
                 str(out)])
    err = capsys.readouterr().err
    assert code == 2 and not out.exists()
    assert match in err and len(err.strip().splitlines()) == 1, err
