# Copyright 2026 pr-singularity-monitor maintainers
# SPDX-License-Identifier: Apache-2.0
"""
design-check: per-pair fractions and the pairs a design keeps aligned, on every build.

The pairs kept aligned: 5P-like symmetric build: pair 14 at psi = 0; Table 1: none. Every
build is one that import-geometry makes.
"""

from __future__ import annotations

import json
import pathlib

import numpy as np
import pr4dof_port as port
from pr_singularity_monitor.cli import main
from pr_singularity_monitor.importers import pr4dof_config
import pytest
import yaml

FIXTURE = pathlib.Path(__file__).parent / 'data' / 'pr4dof_config_params.yaml'
KEYS = {'geometry', 'grid', 'grid_poses', 'reachable_poses', 'omega_limit_deg', 'det_jd_limit',
        'det_jd_unit', 'pairs', 'aligned_pairs', 'det_jd_fraction_below'}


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


def test_runs_on_every_imported_build(tmp_path, capsys) -> None:
    data = pr4dof_config.read_config_file(FIXTURE)
    for robot, nums in pr4dof_config.robots(data).items():
        for n in nums:
            report = design(capsys, '--geometry', str(imported(tmp_path, robot, n)))
            capsys.readouterr()
            assert set(report) >= KEYS, (robot, n)
            assert report['reachable_poses'] > 0, (robot, n)
    geometry = str(imported(tmp_path, 'robot_5p', 1))
    capsys.readouterr()
    assert main(['design-check', '--geometry', geometry]) == 0
    assert 'aligned by design' in capsys.readouterr().out
    assert main(['design-check', '--omega-limit-deg', '0']) == 2
