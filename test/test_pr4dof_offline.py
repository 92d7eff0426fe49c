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
Per-pair limits in the offline tools, and check-trajectory on the builders' reference formats.

The offline tools: analyze, calibrate, verify, check-trajectory, the limits YAML. The
builders' reference formats (ref_cart_*, ref_qinde_*) are tried on files of their format
written here.
"""

from __future__ import annotations

import json
import math
import pathlib

import numpy as np
from pr_singularity_monitor.analysis.analyze import analyze
from pr_singularity_monitor.analysis.calibration import read_limits_yaml
from pr_singularity_monitor.analysis.recording import load_recording
from pr_singularity_monitor.cli import main
from pr_singularity_monitor.importers import pr4dof_config
from pr_singularity_monitor.kinematics import Robot
from pr_singularity_monitor.monitoring.decision import Limits
import pytest

BAGS = pathlib.Path(__file__).resolve().parent.parent / 'bags'
FIXTURE = pathlib.Path(__file__).parent / 'data' / 'pr4dof_config_params.yaml'
PAIR_14_OFF = ['1.8', '1.8', '0', '1.8', '1.8', '1.8']


def run_json(capsys: pytest.CaptureFixture[str], *argv: str) -> dict:
    assert main(list(argv)) == 0
    return json.loads(capsys.readouterr().out)


@pytest.fixture()
def five_bar(tmp_path: pathlib.Path) -> tuple[Robot, pathlib.Path]:
    g = pr4dof_config.import_geometry(FIXTURE, 'robot_5p', 1)
    path = tmp_path / 'five_bar.yaml'
    path.write_text(pr4dof_config.geometry_yaml(g, 'fixture'))
    return Robot(g), path


def home_sweep(n: int = 400) -> np.ndarray:
    """Return a knee-like sweep at psi = 0: x, z and theta move, the orientation stays 'home'."""
    s = np.linspace(0.0, 1.0, n)
    return np.column_stack([0.06 * np.sin(2 * np.pi * s), 0.92 + 0.04 * np.cos(2 * np.pi * s),
                            np.radians(15.0) * np.sin(np.pi * s), np.zeros(n)])


def write_rows(path: pathlib.Path, rows: np.ndarray) -> pathlib.Path:
    """Their layout: no header, space-separated, six decimals, CRLF line ends."""
    path.write_bytes(''.join(' '.join(f'{v:.6f}' for v in row) + '\r\n'
                             for row in rows).encode())
    return path


def test_ref_cart_per_pair_versus_scalar(tmp_path, capsys, five_bar) -> None:
    robot, geometry = five_bar
    poses = home_sweep()
    ref = write_rows(tmp_path / 'ref_cart_SWEEP_CF1_5P_V1.txt', poses)
    assert b'\r\n' in ref.read_bytes()
    scalar = run_json(capsys, 'check-trajectory', '--pr4dof-ref', str(ref), '--period', '0.01',
                      '--geometry', str(geometry), '--json')
    assert scalar['samples'] == len(poses)
    assert scalar['first_sample'] == 0 and scalar['dominant_pair'] == [1, 4]
    per_pair = run_json(capsys, 'check-trajectory', '--pr4dof-ref', str(ref), '--geometry',
                        str(geometry), '--omega-limits-deg', *PAIR_14_OFF, '--json')
    assert per_pair['first_sample'] is None and per_pair['samples_below'] == 0
    assert per_pair['limits']['unjudged_pairs'] == ['14']
    rounded = np.round(poses, 6)
    ind = robot.indices(rounded)
    judged = np.delete(ind.omega_deg, 2, axis=1)
    assert per_pair['omega_min_deg'] == pytest.approx(float(judged.min()), abs=1e-9)
    assert per_pair['dominant_pair'] != [1, 4]
    # the row period sets the time axis
    assert per_pair['first_predicted_time_s'] is None


def test_ref_qinde_goes_through_forward_kinematics(tmp_path, capsys, five_bar) -> None:
    robot, geometry = five_bar
    poses = home_sweep(200)
    poses[:, 3] = np.radians(4.0) * np.sin(np.linspace(0, np.pi, len(poses)))
    q = write_rows(tmp_path / 'ref_qinde_SWEEP_CF1_5P_V1.txt', robot.inverse(poses))
    cart = write_rows(tmp_path / 'ref_cart_SWEEP_CF1_5P_V1.txt', poses)
    from_q = run_json(capsys, 'check-trajectory', '--pr4dof-qinde', str(q), '--geometry',
                      str(geometry), '--json')
    from_x = run_json(capsys, 'check-trajectory', '--pr4dof-ref', str(cart), '--geometry',
                      str(geometry), '--json')
    assert from_q['samples'] == from_x['samples'] == len(poses)
    # lengths rounded to 1 um: the recovered path's indices agree closely
    assert from_q['det_jd_min'] == pytest.approx(from_x['det_jd_min'], rel=1e-3)
    assert from_q['omega_min_deg'] == pytest.approx(from_x['omega_min_deg'], abs=0.05)
    assert from_q['first_sample'] == from_x['first_sample']


@pytest.mark.parametrize(('content', 'match'), [
    ('0.1 0.9 0.0\r\n', ':1: 3 values, need 4'),
    ('0.1 0.9 0.0 0.0\r\n0.1 0.9 x 0.0\r\n', ':2: not a number'),
    ('\r\n\r\n', 'no rows'),
    ('0.1 0.9 nan 0.0\r\n', ':1: non-finite'),
])
def test_bad_reference_files_are_one_line_errors(tmp_path, capsys, content: str,
                                                 match: str) -> None:
    path = tmp_path / 'ref_cart_bad.txt'
    path.write_bytes(content.encode())
    assert main(['check-trajectory', '--pr4dof-ref', str(path)]) == 2
    err = capsys.readouterr().err
    assert match in err and len(err.strip().splitlines()) == 1


def test_analyze_over_judged_pairs(capsys) -> None:
    bag = str(BAGS / 'TT1')
    full = run_json(capsys, 'analyze', bag, '--json')
    assert full['dominant_pair'] == [3, 4]
    off = run_json(capsys, 'analyze', bag, '--json', '--omega-limits-deg', '1.8', '1.8', '1.8',
                   '1.8', '1.8', '0')
    assert off['limits']['unjudged_pairs'] == ['34']
    assert off['dominant_pair'] != [3, 4]
    others = {lab: v for lab, v in full['omega_min_deg'].items() if lab != '34'}
    assert off['omega_min_overall_deg'] == pytest.approx(min(others.values()), abs=1e-12)


def test_calibrate_not_judged_writes_per_pair_limits(tmp_path, capsys, ros_context_factory,
                                                     robot: Robot) -> None:
    limits = tmp_path / 'limits.yaml'
    tt = [str(BAGS / f'TT{k}') for k in range(1, 10)]
    assert main(['calibrate', *tt, '--not-judged', '34', '--out', str(limits)]) == 0
    assert 'over pairs other than 34' in capsys.readouterr().out
    lim = read_limits_yaml(limits)
    assert lim.omega_limits_deg[5] == 0.0
    assert lim.omega_limits_deg[:5] == (lim.omega_limit_deg,) * 5
    # independent: mean over the TT of the smallest Omega of pairs other than 34 (valid part)
    mins = []
    for bag in tt:
        a = analyze(load_recording(bag), robot, Limits())
        mins.append(float(np.min(a.measured.omega_deg[:a.valid, :5])))
    assert lim.omega_limit_deg == pytest.approx(round(sum(mins) / len(mins), 2), abs=1e-9)
    code = main(['verify', *(str(BAGS / f'VT{k}') for k in (1, 2, 3)), '--limits', str(limits)])
    assert code in (0, 1) and 'pair(s) 34 not judged' in capsys.readouterr().out

    from pr_singularity_monitor.nodes.monitor import MonitorNode
    node = MonitorNode(context=ros_context_factory(['--ros-args', '--params-file', str(limits)]))
    try:
        assert node.limits.omega_limits_deg == lim.omega_limits_deg
        assert node.limits.unjudged_pairs == ('34',)
    finally:
        node.destroy_node()
    assert main(['calibrate', *tt[:2], '--not-judged', '12', '13', '14', '23', '24', '34',
                 '--out', str(limits)]) == 2
    assert 'no Omega pair' in capsys.readouterr().err


def test_check_trajectory_reads_per_pair_limits_from_the_file(tmp_path, capsys,
                                                              five_bar) -> None:
    robot, geometry = five_bar
    ref = write_rows(tmp_path / 'ref_cart_SWEEP.txt', home_sweep(100))
    limits = tmp_path / 'limits.yaml'
    limits.write_text('singularity_monitor:\n  ros__parameters:\n    det_jd_limit: 0.015\n'
                      '    omega_limit_deg: 1.8\n'
                      '    omega_limits_deg: [1.8, 1.8, 0.0, 1.8, 1.8, 1.8]\n')
    out = run_json(capsys, 'check-trajectory', '--pr4dof-ref', str(ref), '--geometry',
                   str(geometry), '--limits', str(limits), '--json')
    assert out['first_sample'] is None
    assert math.isclose(out['limits']['omega_limits_deg']['14'], 0.0)
