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
design-check: per-pair fractions and the pairs that stay below their limit over a locus.

On the fixture's 17 builds (every one made by import-geometry): the mirror-symmetric 5P-like
builds keep pair 14 aligned at psi = 0 (exactly), the nearly symmetric robot_5p 8 keeps it
below the limit there (a few thousandths of a degree, not 0), every other build has none. The
loci are held against the port of their formulas (test/pr4dof_port.py) off the grid.
"""

from __future__ import annotations

import json
import pathlib

import numpy as np
import pr4dof_builds as builds
import pr4dof_port as port
from pr_singularity_monitor.analysis.design import design_check
from pr_singularity_monitor.cli import main
from pr_singularity_monitor.importers import pr4dof_config
from pr_singularity_monitor.kinematics import Robot
import pytest
import yaml

FIXTURE = pathlib.Path(__file__).parent / 'data' / 'pr4dof_config_params.yaml'
KEYS = {'geometry', 'grid', 'grid_poses', 'reachable_poses', 'omega_limit_deg', 'det_jd_limit',
        'det_jd_unit', 'pairs', 'aligned_pairs', 'det_jd_fraction_below', 'omega_limits_deg'}
LOCUS_KEYS = {'pair', 'locus', 'poses', 'omega_max_deg', 'limit_deg', 'judged', 'alignment',
              'det_jd_abs_min', 'det_jd_abs_max', 'kind'}


def design(capsys: pytest.CaptureFixture[str], *argv: str) -> dict:
    capsys.readouterr()
    assert main(['design-check', *argv, '--json']) == 0
    return json.loads(capsys.readouterr().out)


def imported(tmp_path: pathlib.Path, robot: str, config: int) -> pathlib.Path:
    out = tmp_path / f'{robot}_{config}.yaml'
    assert main(['import-geometry', str(FIXTURE), '--robot', robot, '--config', str(config),
                 '--out', str(out)]) == 0
    return out


def test_symmetric_build_has_pair_14_aligned_at_psi_zero(tmp_path, capsys) -> None:
    report = design(capsys, '--geometry', str(imported(tmp_path, 'robot_5p', 1)))
    assert set(report) >= KEYS and report['reachable_poses'] > 1000
    loci = {(a['pair'], a['locus']) for a in report['aligned_pairs']}
    assert ('14', 'psi_deg = 0') in loci
    entry = next(a for a in report['aligned_pairs'] if a['pair'] == '14')
    assert entry['det_jd_abs_max'] > 0.01 and entry['omega_max_deg'] < 1e-6
    assert entry['alignment'] == 'exact' and entry['judged']
    assert report['pairs']['14']['fraction_below'] > report['pairs']['12']['fraction_below']
    # Independent of our kinematics: their formulas give Omega_14 = 0 off the grid too.
    vec = np.array(yaml.safe_load(FIXTURE.read_text())['robot_5p']['geometry'][1])
    rng = np.random.default_rng(5)
    poses = np.column_stack([rng.uniform(-0.05, 0.05, 30), rng.uniform(0.88, 0.98, 30),
                             rng.uniform(-0.3, 0.3, 30), np.zeros(30)])
    omega, converged = port.ang_ots_deg(poses, vec)
    assert converged.all() and np.all(omega[:, 2] < 1e-6)
    assert np.all(np.abs(np.linalg.det(port.forward_jacobian(poses, vec))) > 1e-3)


def test_table_1_has_no_aligned_pair(capsys) -> None:
    report = design(capsys)
    assert report['aligned_pairs'] == []
    assert report['geometry'] == 'upv-3ups-rpu-table1'
    assert report['grid']['psi_deg']['points'] == 13


def test_asymmetric_build_of_the_same_family_has_none(tmp_path, capsys) -> None:
    report = design(capsys, '--geometry', str(imported(tmp_path, 'robot_5p', 3)))
    assert report['aligned_pairs'] == []


EXPECTED = {('robot_5p', n): ('14', 'psi_deg = 0', 'exact') for n in (1, 2, 5, 6, 7)}
EXPECTED[('robot_5p', 8)] = ('14', 'psi_deg = 0', 'below_limit')


def test_every_build_gets_its_loci(tmp_path, capsys) -> None:
    for robot, n in builds.BUILDS:
        report = design(capsys, '--geometry', str(imported(tmp_path, robot, n)))
        assert set(report) >= KEYS and report['reachable_poses'] > 1000, (robot, n)
        found = [(a['pair'], a['locus'], a['alignment']) for a in report['aligned_pairs']]
        assert found == ([EXPECTED[(robot, n)]] if (robot, n) in EXPECTED else []), (robot, n)
        for a in report['aligned_pairs']:
            assert set(a) == LOCUS_KEYS and a['judged'] and a['limit_deg'] == 1.8
            assert a['omega_max_deg'] < 1.8 and a['kind'] in ('ac_locus', 'touches_type2')
            assert (a['omega_max_deg'] < 1e-6) == (a['alignment'] == 'exact')


def test_nearly_symmetric_build_below_the_limit_not_zero(tmp_path, capsys) -> None:
    """robot_5p 8 (R2 != R3): Omega_14 small over psi = 0, by their formulas too, not 0."""
    geometry = imported(tmp_path, 'robot_5p', 8)
    report = design(capsys, '--geometry', str(geometry))
    entry = next(a for a in report['aligned_pairs'] if a['pair'] == '14')
    assert 1e-4 < entry['omega_max_deg'] < 0.05
    vec = builds.vector(FIXTURE, 'robot_5p', 8)
    robot = Robot(pr4dof_config.import_geometry(FIXTURE, 'robot_5p', 8))
    poses = builds.reachable(robot, 60, 11, psi=0.0)
    omega, converged = port.ang_ots_deg(poses, vec)
    assert converged.all()
    assert np.all(omega[:, 2] < 1.8) and np.max(omega[:, 2]) > 1e-5
    off = builds.reachable(robot, 60, 12, psi=np.radians(15.0))
    assert np.min(port.ang_ots_deg(off, vec)[0][:, 2]) > 1.8     # a locus, not the workspace
    # the verdict follows the limit: at half the locus' maximum the slice no longer counts
    half = [1.8, 1.8, entry['omega_max_deg'] / 2, 1.8, 1.8, 1.8]
    assert design_check(robot, 1.8, 0.015, pair_limits_deg=half)['aligned_pairs'] == []
    capsys.readouterr()
    assert main(['design-check', '--geometry', str(geometry)]) == 0
    text = capsys.readouterr().out
    assert 'pair 14 below its limit 1.8 deg over all of psi_deg = 0' in text
    assert 'stops the robot at every pose there' in text


def test_a_pair_not_judged(tmp_path, capsys) -> None:
    """0 = not judged: an exact alignment is still listed (judged false), a small one is not."""
    off = ['1.8', '1.8', '0', '1.8', '1.8', '1.8']
    exact = design(capsys, '--geometry', str(imported(tmp_path, 'robot_5p', 1)),
                   '--omega-limits-deg', *off)
    assert [(a['pair'], a['judged'], a['limit_deg']) for a in exact['aligned_pairs']] == [
        ('14', False, 0.0)]
    assert exact['pairs']['14']['fraction_below'] is None
    assert exact['omega_limits_deg']['14'] == 0.0
    near = design(capsys, '--geometry', str(imported(tmp_path, 'robot_5p', 8)),
                  '--omega-limits-deg', *off)
    assert near['aligned_pairs'] == []
    limits = tmp_path / 'limits.yaml'
    limits.write_text('/**:\n  ros__parameters:\n    det_jd_limit: 0.02\n'
                      '    omega_limit_deg: 1.5\n'
                      '    omega_limits_deg: [1.5, 1.5, 0.0, 1.5, 1.5, 1.5]\n')
    from_file = design(capsys, '--geometry', str(imported(tmp_path, 'robot_5p', 8)),
                       '--limits', str(limits))
    assert from_file['aligned_pairs'] == [] and from_file['det_jd_limit'] == 0.02
    assert from_file['omega_limits_deg']['12'] == 1.5


def test_text_report_and_bad_limits(tmp_path, capsys) -> None:
    geometry = str(imported(tmp_path, 'robot_5p', 1))
    capsys.readouterr()
    assert main(['design-check', '--geometry', geometry]) == 0
    assert 'pair 14 aligned by design over all of psi_deg = 0' in capsys.readouterr().out
    assert main(['design-check', '--omega-limit-deg', '0']) == 2
    assert main(['design-check', '--limits', str(tmp_path / 'missing.yaml')]) == 2
