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

"""Loess smoothing, analyze, calibrate, verify, plots and the offline commands."""

from __future__ import annotations

import json
import math
import pathlib

import numpy as np
from pr_singularity_monitor.analysis.analyze import analyze
from pr_singularity_monitor.analysis.calibration import (calibrate, read_limits_yaml,
                                                         TrajectoryMinima, verify,
                                                         write_limits_yaml)
from pr_singularity_monitor.analysis.recording import load_recording
from pr_singularity_monitor.analysis.smoothing import loess
from pr_singularity_monitor.cli import main
from pr_singularity_monitor.kinematics import Robot
from pr_singularity_monitor.monitoring.decision import Limits
from pr_singularity_monitor.sim.ideal import trajectory_bag
from pr_singularity_monitor.sim.trajectories import BY_NAME
import pytest
import yaml

BAGS = pathlib.Path(__file__).resolve().parent.parent / 'bags'


def test_loess_reproduces_lines_and_parabolas_and_reduces_noise() -> None:
    t = np.linspace(0, 2, 241)
    out = np.linspace(0.1, 1.9, 19)
    np.testing.assert_allclose(loess(t, 3 * t - 1, out), 3 * out - 1, atol=1e-12)
    np.testing.assert_allclose(loess(t, t ** 2, out, degree=2), out ** 2, atol=1e-12)
    rng = np.random.default_rng(0)
    noisy = 0.05 * np.sin(t) + rng.normal(0, 1e-3, len(t))     # curvature bias < 1e-4
    err = loess(t, noisy, out) - 0.05 * np.sin(out)
    assert np.sqrt(np.mean(err ** 2)) < 0.4e-3                  # noise of 1e-3 cut > 2.5x
    two = loess(t, np.column_stack([t, 2 * t]), out)
    np.testing.assert_allclose(two[:, 1], 2 * out, atol=1e-12)
    assert np.isnan(loess(t, t, [5.0])[0])
    with pytest.raises(ValueError, match='increasing'):
        loess(t[::-1], t, out)


def test_analyze_an_ideal_bag_equals_the_core(tmp_path: pathlib.Path, robot: Robot) -> None:
    """Exact poses at 120 Hz of a smooth path: the 0.1 s samples are the core's indices."""
    spec = BY_NAME['TT6']
    ref = spec.poses()
    t_ref = np.arange(len(ref)) * 0.1
    t_fine = np.arange(0, t_ref[-1] + 1e-9, 1 / 120)
    fine = np.column_stack([np.interp(t_fine, t_ref, ref[:, i]) for i in range(4)])
    bag = trajectory_bag(tmp_path / 'ideal', robot, fine)
    a = analyze(load_recording(bag), robot, Limits())
    core = robot.indices(a.measured.pose)
    np.testing.assert_allclose(a.measured.det_jd, core.det_jd, rtol=1e-12, atol=1e-15)
    truth = np.column_stack([np.interp(a.t, t_fine - t_fine[0] + a.recording.t_pose[0],
                                       fine[:, i]) for i in range(4)])
    np.testing.assert_allclose(a.measured.pose, truth, atol=2e-5)
    np.testing.assert_allclose(a.measured.det_jd, robot.indices(truth).det_jd, atol=1e-5)
    assert a.summary['stop_sample'] is None and a.summary['samples'] == len(a.t)


def test_analyze_json_and_csv_of_a_shipped_bag(tmp_path: pathlib.Path,
                                               capsys: pytest.CaptureFixture[str]) -> None:
    out_csv = tmp_path / 'tt2.csv'
    assert main(['analyze', str(BAGS / 'TT2'), '--json', '--csv', str(out_csv)]) == 0
    summary = json.loads(capsys.readouterr().out)
    for key in ('samples', 'det_jd_min', 'det_jd_min_sample', 'omega_min_deg', 'dominant_pair',
                'stop_sample'):
        assert key in summary
    assert set(summary['omega_min_deg']) == {'12', '13', '14', '23', '24', '34'}
    assert summary['execution']['result'] == 'stopped'
    assert summary['samples'] == summary['execution']['stopped_at_sample'] + 1
    assert summary['stop_sample'] is not None
    assert summary['stop_sample'] < summary['execution']['stopped_at_sample']
    assert summary['reference']['det_jd_min'] == pytest.approx(0.0, abs=5e-4)
    rows = out_csv.read_text().splitlines()
    assert len(rows) == summary['samples_recorded'] + 1
    header = rows[0].split(',')
    table = [dict(zip(header, r.split(','))) for r in rows[1:]]
    levels = [r['level'] for r in table]
    assert levels.index('STOP') == summary['stop_sample']
    # The summary's values are the minima of its own per-sample table (before loss of control).
    before = [r for r in table if r['before_loss'] == '1']
    assert len(before) == summary['samples']
    det = [abs(float(r['det_jd'])) for r in before]
    assert summary['det_jd_min'] == pytest.approx(min(det), abs=1e-6)      # CSV has 6 decimals
    assert summary['det_jd_min_sample'] == int(np.argmin(det))
    for pair in ('12', '13', '14', '23', '24', '34'):
        column = [float(r[f'omega_{pair}_deg']) for r in before]
        assert summary['omega_min_deg'][pair] == pytest.approx(min(column), abs=1e-4)
    assert summary['dominant_pair'] == [3, 4] and before[summary['omega_min_sample']][
        'dominant_pair'] == '34'


def minima(name: str, det: float, om: float, completed: bool = True,
           det_end: float | None = None, om_end: float | None = None) -> TrajectoryMinima:
    return TrajectoryMinima(name, det, om, (3, 4), completed, None if completed else 10,
                            det if det_end is None else det_end, om if om_end is None else om_end)


def test_calibrate_is_the_rounded_mean() -> None:
    cal = calibrate([minima('a', 0.0113, 1.0508), minima('b', 0.0152, 1.9782),
                     minima('c', 0.0207, 3.1103)])
    assert cal.det_jd_mean == pytest.approx((0.0113 + 0.0152 + 0.0207) / 3)
    assert cal.det_jd_limit == 0.016 and cal.omega_limit_deg == 2.05
    table5 = [(0.0041, 0.0), (0.0113, 1.0508), (0.0109, 0.9470), (0.0152, 1.9782),
              (0.0163, 1.1556), (0.0195, 2.6781), (0.0207, 3.1103), (0.0217, 2.6425),
              (0.0166, 2.5478)]
    paper = calibrate([minima(f'TT{k + 1}', d, o) for k, (d, o) in enumerate(table5)])
    assert (paper.det_jd_limit, paper.omega_limit_deg) == (0.015, 1.79)
    with pytest.raises(ValueError):
        calibrate([])


def test_limits_file_round_trip_and_errors(tmp_path: pathlib.Path) -> None:
    cal = calibrate([minima('a', 0.0113, 1.05), minima('b', 0.0152, 1.98)])
    path = tmp_path / 'limits.yaml'
    write_limits_yaml(path, cal)
    lim = read_limits_yaml(path)
    assert (lim.det_jd_limit, lim.omega_limit_deg, lim.n_test) == (cal.det_jd_limit,
                                                                   cal.omega_limit_deg, 2)
    data = yaml.safe_load(path.read_text())
    assert set(data['/**']['ros__parameters']) == {
        'det_jd_limit', 'omega_limit_deg', 'calibration_source'}
    (tmp_path / 'bad.yaml').write_text('other: 1\n')
    with pytest.raises(ValueError, match='not a monitor params file'):
        read_limits_yaml(tmp_path / 'bad.yaml')


def test_verify_rules() -> None:
    complete = minima('v1', 0.016, 2.5)                                  # above both, complete
    protected = minima('v2', 0.012, 1.4, completed=False)                # below both, lost
    result = verify([complete, protected, minima('v3', 0.014, 1.6, completed=False)],
                    0.015, 1.8, n_test=9)
    assert result.passed and result.required == 3 and result.problems == []
    # Like the paper's VT3: |det_jd| above its limit, Omega below, control lost.
    vt3 = minima('v3', 0.017, 1.2, completed=False)
    mixed = verify([complete, protected, vt3], 0.015, 1.8, n_test=9)
    assert not mixed.passed and not mixed.det_limit_ok and mixed.omega_limit_ok
    assert [v.det_rule_ok for v in mixed.verdicts] == [True, True, False]
    few = verify([complete, protected], 0.015, 1.8, n_test=9)
    assert not few.passed and not few.enough_trajectories and 'at least 3' in few.problems[0]
    far = verify([minima('v5', 0.05, 20.0)] * 3, 0.015, 1.8, n_test=9)
    assert not far.passed and any('not near' in p for p in far.problems)


def test_calibrate_verify_commands_and_monitor_loads_the_file(
        tmp_path: pathlib.Path, capsys: pytest.CaptureFixture[str], ros_context_factory) -> None:
    limits = tmp_path / 'limits.yaml'
    tt = [str(BAGS / f'TT{k}') for k in range(1, 10)]
    assert main(['calibrate', *tt, '--out', str(limits)]) == 0
    out = capsys.readouterr().out
    assert 'Average' in out and 'stops at sample' in out
    lim = read_limits_yaml(limits)
    assert lim.n_test == 9
    code = main(['verify', *(str(BAGS / f'VT{k}') for k in (1, 2, 3)), '--limits', str(limits)])
    assert code == 0 and 'verification PASSED' in capsys.readouterr().out
    assert main(['verify', str(BAGS / 'VT1'), '--limits', str(limits)]) == 1
    assert 'needs at least 3' in capsys.readouterr().out

    from pr_singularity_monitor.nodes.monitor import MonitorNode
    context = ros_context_factory(['--ros-args', '--params-file', str(limits)])
    node = MonitorNode(context=context)
    try:
        assert node.limits.det_jd_limit == lim.det_jd_limit
        assert node.limits.omega_limit_deg == lim.omega_limit_deg
    finally:
        node.destroy_node()


def test_plots_are_written(tmp_path: pathlib.Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(['plot', str(BAGS / 'TT2'), str(BAGS / 'VT1'), '--out', str(tmp_path)]) == 0
    names = {p.name for p in tmp_path.glob('*.png')}
    assert {'TT2_indices.png', 'VT1_indices.png', 'VT1_rate.png', 'TT_family.png',
            'VT_family.png'} <= names
    for p in tmp_path.glob('*.png'):
        data = p.read_bytes()
        assert data[:8] == b'\x89PNG\r\n\x1a\n' and len(data) > 10_000


def test_check_trajectory(tmp_path: pathlib.Path, capsys: pytest.CaptureFixture[str],
                          robot: Robot) -> None:
    poses = BY_NAME['TT2'].poses()
    plan = tmp_path / 'plan.csv'
    lines = ['t,x,z,theta_deg,psi_deg'] + [
        f'{0.1 * k:.1f},{x:.6f},{z:.6f},{math.degrees(th):.6f},{math.degrees(ps):.6f}'
        for k, (x, z, th, ps) in enumerate(poses)]
    plan.write_text('\n'.join(lines) + '\n')
    assert main(['check-trajectory', str(plan), '--json']) == 0
    result = json.loads(capsys.readouterr().out)
    ind = robot.indices(poses)
    assert result['samples'] == len(poses)
    # (the plan file rounds the poses to 1e-6 m / deg)
    closest = ind.det_jd[int(np.argmin(np.abs(ind.det_jd)))]          # signed, nearest to 0
    assert result['det_jd_min'] == pytest.approx(float(closest), abs=1e-7)
    assert result['omega_min_deg'] == pytest.approx(float(np.min(ind.omega_min_deg)), abs=1e-4)
    below = (np.abs(ind.det_jd) < 0.015) | (ind.omega_min_deg < 1.8) | (np.sign(ind.det_jd) < 0)
    assert result['first_sample'] == int(np.argmax(below))
    assert result['samples_below'] == int(below.sum())
    assert result['time_left_s'] == pytest.approx(0.1 * result['first_sample'])
    plan.write_text('t,x,z\n0,0,0.7\n')
    assert main(['check-trajectory', str(plan)]) == 2
    assert 'missing column' in capsys.readouterr().err
