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
Strokes are their own input: q_lim by default, --strokes over it, always said where from.

A reference past the strokes is a report (sample numbers, mm), not a refused file; the expected
samples and distances come from the port of their inverse kinematics (test/pr4dof_port.py), not
from ours. import-geometry never keeps the 0.45-1.10 m of Table 1 silently.
"""

from __future__ import annotations

import json
import pathlib

import numpy as np
import pr4dof_builds as builds
import pr4dof_port as port
from pr_singularity_monitor.cli import main
from pr_singularity_monitor.kinematics import Geometry, Robot
import pytest
import yaml

Q_MIN, Q_MAX = [0.78, 0.78, 0.78, 0.70], [1.16, 1.16, 1.16, 1.09]   # the fixture's robot_5p


def geometry(tmp_path: pathlib.Path, *extra: str) -> pathlib.Path:
    out = tmp_path / 'g.yaml'
    assert main(['import-geometry', str(builds.FIXTURE), '--robot', 'robot_5p', '--config', '1',
                 '--out', str(out), *extra]) == 0
    return out


def write_rows(path: pathlib.Path, rows: np.ndarray) -> pathlib.Path:
    """Their layout: no header, space-separated, six decimals, CRLF."""
    path.write_bytes(''.join(' '.join(f'{v:.6f}' for v in r) + '\r\n' for r in rows).encode())
    return path


def dip(n: int = 300) -> np.ndarray:
    """Poses whose theta swings so far that q13 runs below its 0.78 m stroke in the middle."""
    s = np.linspace(0.0, 1.0, n)
    return np.column_stack([np.full(n, -0.3), np.full(n, 0.84), -0.3 * np.sin(np.pi * s),
                            np.radians(3.0) * np.ones(n)])


def test_import_says_where_the_strokes_come_from(tmp_path, capsys) -> None:
    path = geometry(tmp_path)
    out = capsys.readouterr().out
    assert 'q_min [0.78, 0.78, 0.78, 0.7] q_max [1.16, 1.16, 1.16, 1.09] m' in out
    assert 'q_lim of pr4dof_config_params.yaml, robot_5p' in out
    assert 'override with --strokes' in out
    limits = yaml.safe_load(path.read_text())['limits']
    assert limits['strokes_source'] == 'q_lim of pr4dof_config_params.yaml, robot_5p'
    g = Geometry.from_yaml(path)
    assert (list(g.q_min), list(g.q_max)) == (Q_MIN, Q_MAX)
    wide = geometry(tmp_path, '--strokes', '0.7', '0.7', '0.7', '0.6', '1.2', '1.2', '1.2', '1.1')
    assert '(--strokes given to import-geometry)' in capsys.readouterr().out
    assert Geometry.from_yaml(wide).q_min == (0.7, 0.7, 0.7, 0.6)


def test_a_robot_config_params_source_needs_strokes(tmp_path, capsys) -> None:
    vector = builds.vector(builds.FIXTURE, 'robot_5p', 1).tolist()
    params = tmp_path / 'params.yaml'
    params.write_text(yaml.safe_dump({'for_kin': {'ros__parameters': {
        'robot_config_params': vector, 'tol': 1e-7}}}))
    out = tmp_path / 'g.yaml'
    assert main(['import-geometry', str(params), '--out', str(out)]) == 2
    err = capsys.readouterr().err
    assert 'robot_config_params only' in err and '--strokes' in err and '0.45-1.10 m' in err
    assert not out.exists()
    assert main(['import-geometry', str(params), '--out', str(out), '--strokes', *map(
        str, Q_MIN + Q_MAX)]) == 0
    g = Geometry.from_yaml(out)
    assert g.R1 == vector[0] and g.beta_MC == pytest.approx(vector[10], abs=1e-12)
    assert list(g.q_max) == Q_MAX
    no_qlim = tmp_path / 'no_qlim.yaml'
    no_qlim.write_text(yaml.safe_dump({'robot_5p': {'geometry': {1: vector}}}))
    assert main(['import-geometry', str(no_qlim), '--robot', 'robot_5p', '--config', '1',
                 '--out', str(out)]) == 2
    err = capsys.readouterr().err
    assert 'no q_lim' in err and '--strokes' in err


def test_check_trajectory_reports_samples_past_the_strokes(tmp_path, capsys) -> None:
    g = geometry(tmp_path)
    poses = dip()
    ref = write_rows(tmp_path / 'ref_cart_DIP.txt', poses)
    # expected from their inverse kinematics on the rows as written (6 decimals)
    q = np.linalg.norm(port.legs(np.round(poses, 6), builds.vector(builds.FIXTURE, 'robot_5p',
                                                                   1)), axis=-1)
    below = 0.78 - q[:, 0]
    rows = np.nonzero(below > 0)[0]
    assert 20 < len(rows) < len(poses) and np.all(np.diff(rows) == 1)
    assert np.all(q[:, 1:] > np.array(Q_MIN[1:])) and np.all(q < np.array(Q_MAX))
    capsys.readouterr()
    assert main(['check-trajectory', '--pr4dof-ref', str(ref), '--geometry', str(g),
                 '--json']) == 0
    report = json.loads(capsys.readouterr().out)
    assert report['samples'] == len(poses)
    assert report['strokes']['source'] == 'g.yaml: q_lim of pr4dof_config_params.yaml, robot_5p'
    past = report['past_strokes']
    assert past['samples'] == len(rows) and past['first_sample'] == rows[0]
    assert past['max_mm'] == pytest.approx(1000 * below.max(), abs=1e-6)
    assert past['runs'] == [{'actuator': 'q13', 'side': 'below q_min', 'limit_m': 0.78,
                             'first_sample': int(rows[0]), 'last_sample': int(rows[-1]),
                             'samples': len(rows), 'max_mm': pytest.approx(1000 * below.max(),
                                                                           abs=1e-6)}]
    assert main(['check-trajectory', '--pr4dof-ref', str(ref), '--geometry', str(g)]) == 0
    text = capsys.readouterr().out
    assert f'q13 below q_min 0.78 m at samples {rows[0]}-{rows[-1]} ({len(rows)})' in text
    assert 'g.yaml: q_lim of pr4dof_config_params.yaml, robot_5p' in text
    # --strokes over the file's: nothing past, and said so
    assert main(['check-trajectory', '--pr4dof-ref', str(ref), '--geometry', str(g),
                 '--strokes', '0.7', '0.7', '0.7', '0.6', '1.2', '1.2', '1.2', '1.2',
                 '--json']) == 0
    report = json.loads(capsys.readouterr().out)
    assert report['past_strokes']['samples'] == 0 and report['strokes']['source'] == '--strokes'


def test_qinde_past_the_strokes_goes_through_the_forward_kinematics(tmp_path, capsys) -> None:
    g = geometry(tmp_path)
    robot = Robot(Geometry.from_yaml(g))
    poses = dip(120)
    q = robot.inverse(poses)
    assert q[0, 0] > 0.78 > q.min()        # row 0 inside, the middle past q13's stroke
    ref = write_rows(tmp_path / 'ref_qinde_DIP.txt', q)
    capsys.readouterr()
    assert main(['check-trajectory', '--pr4dof-qinde', str(ref), '--geometry', str(g),
                 '--json']) == 0
    report = json.loads(capsys.readouterr().out)
    assert report['samples'] == len(q)
    assert report['past_strokes']['samples'] == int(np.sum(np.round(q[:, 0], 6) < 0.78))
    assert report['past_strokes']['max_mm'] == pytest.approx(1000 * (0.78 - q[:, 0].min()),
                                                             abs=2e-3)


def test_other_bounds_are_still_errors(tmp_path, capsys) -> None:
    g = geometry(tmp_path)
    poses = dip(20)
    poses[7, 1] = 0.01                       # below z_min
    ref = write_rows(tmp_path / 'ref_cart_LOW.txt', poses)
    capsys.readouterr()
    assert main(['check-trajectory', '--pr4dof-ref', str(ref), '--geometry', str(g)]) == 2
    err = capsys.readouterr().err
    assert 'pose 7 is unreachable: z_m 0.0100 m below' in err and 'stroke' not in err


def test_fk_solves_past_the_strokes_and_says_so(tmp_path, capsys) -> None:
    g = geometry(tmp_path)
    robot = Robot(Geometry.from_yaml(g))
    pose = np.array([-0.3, 0.84, -0.3, np.radians(3.0)])
    q = robot.inverse(pose)[0]
    assert q[0] < 0.78
    assert robot.forward(q).reason == 'q is outside the actuator strokes'
    capsys.readouterr()
    assert main(['fk', '--q', *map(str, q), '--geometry', str(g)]) == 0
    out = capsys.readouterr().out
    assert f'q13 below q_min 0.78 m by {1000 * (0.78 - q[0]):.2f} mm' in out
    assert main(['fk', '--q', *map(str, q), '--geometry', str(g), '--json']) == 0
    sols = json.loads(capsys.readouterr().out)
    found = np.array([[s['x'], s['z'], np.radians(s['theta_deg']), np.radians(s['psi_deg'])]
                      for s in sols])
    assert np.min(np.max(np.abs(found - pose), axis=1)) < 1e-7


def test_design_check_scans_within_the_strokes_in_force(tmp_path, capsys) -> None:
    g = geometry(tmp_path)
    capsys.readouterr()
    assert main(['design-check', '--geometry', str(g), '--json']) == 0
    own = json.loads(capsys.readouterr().out)
    assert own['strokes'] == {'q_min': Q_MIN, 'q_max': Q_MAX,
                              'source': 'g.yaml: q_lim of pr4dof_config_params.yaml, robot_5p'}
    assert main(['design-check', '--geometry', str(g), '--json', '--strokes', '0.7', '0.7',
                 '0.7', '0.6', '1.2', '1.2', '1.2', '1.2']) == 0
    wide = json.loads(capsys.readouterr().out)
    assert wide['strokes']['source'] == '--strokes'
    assert wide['reachable_poses'] > own['reachable_poses']
    assert main(['design-check', '--geometry', str(g), '--strokes', '0.9', '0.7', '0.7', '0.6',
                 '0.8', '1.2', '1.2', '1.2']) == 2
    assert '0 < q_min < q_max' in capsys.readouterr().err
