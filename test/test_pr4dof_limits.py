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
import-geometry --sing --limits-out: their own thresholds of one build as our limits file.

From this project's sing.yaml fixture (their layout, own values): per robot and per config (a
config with its own det_jd threshold), written as the params file that `--limits` and the
monitor read, with the provenance; robot_5p's 0 / 0 (their evader off) is no limit at all: exit
code 2 and nothing written, unless limits are given.
"""

from __future__ import annotations

import json
import pathlib

import pr4dof_builds as builds
from pr_singularity_monitor.analysis.calibration import read_limits_yaml
from pr_singularity_monitor.cli import main
import pytest
import yaml


def run_import(tmp_path: pathlib.Path, robot: str, config: int, *extra: str) -> int:
    return main(['import-geometry', str(builds.FIXTURE), '--robot', robot, '--config',
                 str(config), '--out', str(tmp_path / 'G.yaml'), '--sing',
                 str(builds.SING_FIXTURE), '--limits-out', str(tmp_path / 'L.yaml'), *extra])


def sing_value(robot: str, key: str, config: int) -> float:
    return float(yaml.safe_load(builds.SING_FIXTURE.read_text())[robot][key][config])


@pytest.mark.parametrize('config', [1, 3])
def test_per_config_limits_with_provenance(tmp_path, capsys, config: int) -> None:
    assert run_import(tmp_path, 'robot_3ups_rpu', config) == 0
    det = sing_value('robot_3ups_rpu', 'lmin_FJac', config)
    omega = sing_value('robot_3ups_rpu', 'lmin_Ang_OTS', config)
    assert (config == 3) == (det != sing_value('robot_3ups_rpu', 'lmin_FJac', 1))
    lim = read_limits_yaml(tmp_path / 'L.yaml')
    assert (lim.det_jd_limit, lim.omega_limit_deg, lim.omega_limits_deg) == (det, omega, ())
    params = yaml.safe_load((tmp_path / 'L.yaml').read_text())['/**']['ros__parameters']
    source = json.loads(params['calibration_source'])
    assert source['sing_file'] == 'pr4dof_sing.yaml' and source['robot'] == 'robot_3ups_rpu'
    assert source['config'] == config and source['lmin_FJac'] == det
    assert source['det_jd_limit_from'] == f'pr4dof_sing.yaml robot_3ups_rpu lmin_FJac {config}'
    assert source['geometry'] == 'G.yaml' and 'not calibrated here' in source['method']
    out = capsys.readouterr().out
    assert f'det_jd_limit {det:g} m^2 (pr4dof_sing.yaml robot_3ups_rpu lmin_FJac {config})' in out
    # check-trajectory --limits reads it
    plan = tmp_path / 'plan.csv'
    plan.write_text('t,x,z,theta_deg,psi_deg\n0,0.0,0.75,5,5\n0.1,0.0,0.75,6,5\n')
    assert main(['check-trajectory', str(plan), '--geometry', str(tmp_path / 'G.yaml'),
                 '--limits', str(tmp_path / 'L.yaml'), '--json']) == 0
    report = json.loads(capsys.readouterr().out)
    assert report['limits']['det_jd_limit'] == det


def test_the_monitor_reads_the_file(tmp_path, ros_context_factory) -> None:
    assert run_import(tmp_path, 'robot_3ups_rpu', 3) == 0
    from pr_singularity_monitor.nodes.monitor import MonitorNode

    node = MonitorNode(context=ros_context_factory(
        ['--ros-args', '--params-file', str(tmp_path / 'L.yaml')]))
    try:
        assert node.limits.det_jd_limit == sing_value('robot_3ups_rpu', 'lmin_FJac', 3)
        assert node.limits.omega_limit_deg == sing_value('robot_3ups_rpu', 'lmin_Ang_OTS', 3)
        assert json.loads(node.calibration_source)['config'] == 3
    finally:
        node.destroy_node()


def test_their_5p_zeros_are_no_limit(tmp_path, capsys) -> None:
    assert sing_value('robot_5p', 'lmin_FJac', 1) == 0.0
    assert run_import(tmp_path, 'robot_5p', 1) == 2
    err = capsys.readouterr().err
    assert 'no limit exists for det_jd_limit, omega_limit_deg' in err
    assert 'their evader is off' in err and 'nothing written' in err
    assert len(err.strip().splitlines()) == 1
    assert not (tmp_path / 'L.yaml').exists() and not (tmp_path / 'G.yaml').exists()
    # one of the two given is not enough
    assert run_import(tmp_path, 'robot_5p', 1, '--det-jd-limit', '0.02') == 2
    assert 'no limit exists for omega_limit_deg' in capsys.readouterr().err
    # explicit limits: written, and the file says where each came from
    assert run_import(tmp_path, 'robot_5p', 1, '--det-jd-limit', '0.02', '--omega-limits-deg',
                      '1.8', '1.8', '0', '1.8', '1.8', '1.8') == 0
    lim = read_limits_yaml(tmp_path / 'L.yaml')
    assert lim.det_jd_limit == 0.02 and lim.omega_limits_deg == (1.8, 1.8, 0.0, 1.8, 1.8, 1.8)
    params = yaml.safe_load((tmp_path / 'L.yaml').read_text())['/**']['ros__parameters']
    source = json.loads(params['calibration_source'])
    assert source['det_jd_limit_from'] == '--det-jd-limit' and source['unjudged_pairs'] == ['14']
    assert source['lmin_FJac'] == 0.0 and source['method'].startswith('given to import-geometry')


@pytest.mark.parametrize(('extra', 'match'), [
    (['--det-jd-limit', '-0.01', '--omega-limit-deg', '1.8'], 'the monitor would refuse'),
    (['--omega-limit-deg', 'nan', '--det-jd-limit', '0.02'], 'the monitor would refuse'),
])
def test_limits_the_monitor_would_refuse_are_not_written(tmp_path, capsys, extra,
                                                         match: str) -> None:
    assert run_import(tmp_path, 'robot_5p', 1, *extra) == 2
    assert match in capsys.readouterr().err
    assert not (tmp_path / 'L.yaml').exists()


def test_unknown_config_and_misuse(tmp_path, capsys) -> None:
    bad = tmp_path / 'sing.yaml'
    bad.write_text('robot_3ups_rpu:\n  lmin_Ang_OTS: {1: 2.0}\n  lmin_FJac: {1: 0.01}\n')
    code = main(['import-geometry', str(builds.FIXTURE), '--robot', 'robot_3ups_rpu',
                 '--config', '3', '--out', str(tmp_path / 'G.yaml'), '--sing', str(bad),
                 '--limits-out', str(tmp_path / 'L.yaml')])
    assert code == 2 and 'lmin_FJac has no config 3 (it has 1)' in capsys.readouterr().err
    assert main(['import-geometry', str(builds.FIXTURE), '--robot', 'robot_5p', '--config', '1',
                 '--out', str(tmp_path / 'G.yaml'), '--sing', str(builds.SING_FIXTURE)]) == 2
    assert 'for --limits-out' in capsys.readouterr().err
    assert not (tmp_path / 'G.yaml').exists()
