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
The closed-loop simulator: plants, sensors, the session, and the simulate command.

Synthetic references only (the paper-style trajectories of sim/trajectories.py, resampled to
10 ms); the builders' own files are read only when PR4DOF_REPLAY_DIR points at their replay log
folder (test_plant_a_fit_on_their_log).
"""

from __future__ import annotations

import json
import math
import os
import pathlib

import numpy as np
from pr_singularity_monitor.cli import main
from pr_singularity_monitor.contenders import FACTORIES
from pr_singularity_monitor.kinematics import Robot
from pr_singularity_monitor.monitoring.core import MonitorCore
from pr_singularity_monitor.monitoring.decision import Limits
from pr_singularity_monitor.paper import SAMPLE_PERIOD_S
from pr_singularity_monitor.sim import plant_fit
from pr_singularity_monitor.sim.measurement import Sensors
from pr_singularity_monitor.sim.plants import PlantA, PlantAParams, PlantB, PlantBParams
from pr_singularity_monitor.sim.references import BadReference, read_reference
from pr_singularity_monitor.sim.session import CSV_COLUMNS, Session, SessionConfig
from pr_singularity_monitor.sim.trajectories import BY_NAME
import pytest

TICK = 0.01


def write_pose_csv(path: pathlib.Path, name: str, start_s: float = 0.0,
                   end_s: float | None = None) -> pathlib.Path:
    """Write a paper-style trajectory (0.1 s samples) as a 10 ms pose CSV (linear between)."""
    poses = BY_NAME[name].poses()
    t = np.arange(len(poses)) * SAMPLE_PERIOD_S
    end_s = t[-1] if end_s is None else end_s
    grid = np.arange(int(round((end_s - start_s) / TICK)) + 1) * TICK + start_s
    rows = np.column_stack([grid - start_s] + [np.interp(grid, t, poses[:, i])
                                               for i in range(4)])
    lines = ['t_s,x_m,z_m,theta_rad,psi_rad'] + [','.join(f'{v:.9f}' for v in r) for r in rows]
    path.write_text('\n'.join(lines) + '\n')
    return path


def run_session(robot: Robot, path: pathlib.Path, contender: str = 'none', seed: int = 0,
                **config) -> tuple[Session, list, dict]:
    ref = read_reference(path, robot)
    session = Session(robot, ref, FACTORIES[contender], Limits(), SessionConfig(**config), seed)
    rows = session.run()
    return session, rows, session.summary(rows)


# --- plants -------------------------------------------------------------------------------


def test_plant_a_step_response_is_the_delayed_exponential() -> None:
    """Oracle: a step through delay d and lag tau is 1 - exp(-(k - d + 1) T / tau) after d."""
    params = PlantAParams(delay_s=(0.01, 0.03, 0.05, 0.02), tau_s=(0.0, 0.04, 0.3, 0.1),
                          bias_m=(0.0, 0.0, 0.0, 0.0))
    plant = PlantA(np.zeros(4), params)
    out = np.array([plant.step(np.ones(4)) for _ in range(200)])   # out[k]: tick k + 1
    for i in range(4):
        d = int(round(params.delay_s[i] / TICK))
        for k in range(200):
            n = (k + 1) - d + 1           # samples of the step the lag has seen at tick k + 1
            if n <= 0:
                expected = 0.0
            elif params.tau_s[i] == 0.0:
                expected = 1.0
            else:
                expected = 1.0 - math.exp(-n * TICK / params.tau_s[i])
            assert out[k, i] == pytest.approx(expected, abs=1e-12), (i, k)


def test_plant_a_adds_its_bias() -> None:
    plant = PlantA([0.7] * 4, PlantAParams(bias_m=(1e-3, -2e-3, 0.0, 5e-4)))
    for _ in range(300):
        q = plant.step(np.full(4, 0.7))
    assert q == pytest.approx([0.701, 0.698, 0.7, 0.7005], abs=1e-9)


def test_the_fit_recovers_a_known_plant(tmp_path: pathlib.Path) -> None:
    """Synthetic log made by an explicit per-sample recursion (not the fit's own filter)."""
    rng = np.random.default_rng(3)
    n = 3000
    t = np.arange(n) * TICK
    ref = np.column_stack([0.7 + 0.02 * np.sin(2 * math.pi * t / p) for p in (7, 9, 11, 13)])
    truth = [(2, 0.04, -1e-4), (4, 0.0, 5e-4), (1, 0.12, 2e-4), (3, 0.3, -4e-4)]
    med = np.empty_like(ref)
    for i, (d, tau, bias) in enumerate(truth):
        a = 1.0 if tau == 0 else 1.0 - math.exp(-TICK / tau)
        y = ref[0, i]
        for k in range(n):
            y = y + a * (ref[max(k - d, 0), i] - y)
            med[k, i] = y + bias
    med += rng.normal(scale=2e-6, size=med.shape)
    for prefix, data in (('ref_qinde', ref), ('mod_qind', ref), ('med_qind', med)):
        (tmp_path / f'{prefix}_T_CF1.txt').write_text(
            '\r\n'.join(' '.join(f'{v:.7f}' for v in row) for row in data) + '\r\n')
    fit = plant_fit.fit_log(tmp_path)
    assert fit.rows == n                   # the applied reference never left the reference
    for a, (d, tau, bias) in zip(fit.actuators, truth):
        assert a.delay_s == pytest.approx(d * TICK, abs=1e-9)
        assert a.tau_s == pytest.approx(tau, abs=0.011)
        assert a.bias_m == pytest.approx(bias, abs=2e-5)
        assert a.rms_m < 1e-5


@pytest.mark.skipif(not os.environ.get('PR4DOF_REPLAY_DIR'),
                    reason='their replay log is not shipped: set PR4DOF_REPLAY_DIR to a folder '
                    'with ref_qinde_*, mod_qind_*, med_qind_* (replay/CF1_V1)')
def test_plant_a_fit_on_their_log() -> None:
    """The shipped defaults are what the fit finds on their TR15 log (docs/simulation.md)."""
    fit = plant_fit.fit_log(os.environ['PR4DOF_REPLAY_DIR'])
    defaults = PlantAParams()
    for i, a in enumerate(fit.actuators):
        assert a.delay_s == pytest.approx(defaults.delay_s[i], abs=1e-9)
        assert a.tau_s == pytest.approx(defaults.tau_s[i], abs=1e-9)
        assert a.bias_m == pytest.approx(defaults.bias_m[i], abs=1e-6)
        assert a.rms_m < a.rms_raw_m       # the model explains part of their tracking error


def test_plant_b_holds_a_constant_command_to_the_encoder_resolution() -> None:
    plant = PlantB([0.70, 0.70, 0.70, 0.60], PlantBParams(m_eff_kg=10.0))
    target = np.array([0.701, 0.699, 0.7005, 0.6003])
    for _ in range(2500):                  # the integral beats Coulomb friction slowly
        q = plant.step(target)
    assert np.all(np.abs(q - target) <= np.array([2e-5, 2e-5, 2e-5, 1e-5 * 3 / 13]))
    assert not plant.oscillation_stop


def test_plant_b_motor_stops_on_a_chattering_command_not_on_a_smooth_one() -> None:
    """Their Motor: EWMA variance of the volts > 5 V^2 ends the run, all motors at 0 V."""
    chatter = PlantB([0.7] * 4, PlantBParams(m_eff_kg=10.0))
    for k in range(100):
        chatter.step(np.array([0.7 + (5e-3 if (k // 2) % 2 else -5e-3)] * 3 + [0.7]))
    assert chatter.oscillation_stop
    smooth = PlantB([0.7] * 4, PlantBParams(m_eff_kg=10.0))
    for k in range(500):                    # 20 mm/s ramps, like their references
        smooth.step(np.full(4, 0.7 + 2e-4 * k))
    assert not smooth.oscillation_stop
    assert float(np.max(smooth.v_var)) < 5.0


def test_plant_b_clamps_at_five_volts() -> None:
    plant = PlantB([0.7] * 4, PlantBParams(m_eff_kg=10.0))
    plant.step(np.full(4, 0.75))           # a 50 mm error asks for far more than 5 V
    assert plant.saturated


# --- sensors ------------------------------------------------------------------------------


def test_sensors_quantise_sample_at_120_hz_and_deliver_late() -> None:
    res = (2e-5, 2e-5, 2e-5, 1e-5 * 3 / 13)
    sensors = Sensors(res, np.random.default_rng(0), noise_m=0.0, noise_deg=0.0,
                      latency_s=0.025)
    fresh, stamps = 0, []
    for k in range(101):
        t = k * TICK
        x = np.array([0.001 * t, 0.7, 0.0, 0.0])
        m = sensors.measure(t, np.array([0.70001, 0.70003, 0.7, 0.6]), x)
        assert m.q[0] == pytest.approx(0.70000, abs=1e-12)
        assert m.q[1] == pytest.approx(0.70004, abs=1e-12)
        if m.pose is not None:
            assert m.t - m.pose_stamp >= 0.025 - 1e-12        # never newer than the latency
            assert m.pose[0] == pytest.approx(0.001 * m.pose_stamp, abs=1e-12)
        fresh += m.fresh
        stamps.append(m.pose_stamp)
    captured = [s for s in dict.fromkeys(stamps) if s == s]
    steps = np.round(np.diff(captured) * 120, 9)          # the newest of 1 or 2 per tick
    assert set(steps.tolist()) <= {1.0, 2.0}
    assert fresh == len(captured) >= 95


def test_sensor_noise_has_the_asked_spread() -> None:
    sensors = Sensors((1e-6,) * 4, np.random.default_rng(1), noise_m=2e-4, noise_deg=0.05)
    x = np.array([0.0, 0.7, 0.1, 0.2])
    errors = []
    for k in range(3000):
        m = sensors.measure(k * TICK, np.full(4, 0.7), x)
        errors.append(np.array(m.pose) - x)
    sd = np.std(np.array(errors), axis=0)
    assert sd[:2] == pytest.approx([2e-4, 2e-4], rel=0.1)
    assert sd[2:] == pytest.approx([math.radians(0.05)] * 2, rel=0.1)


# --- whole sessions -----------------------------------------------------------------------


def test_a_clear_reference_runs_through_untouched(robot: Robot, tmp_path: pathlib.Path) -> None:
    session, rows, s = run_session(robot, write_pose_csv(tmp_path / 'tt7.csv', 'TT7', 0, 8))
    assert isinstance(session.monitor, MonitorCore)          # the node's own rules
    assert s['stops'] == 0 and s['completed'] and not s['loss_of_control']
    assert s['dev_q_max_mm'] == 0.0                           # none: the command IS the reference
    assert all(r.q_cmd == r.q_ref for r in rows)
    assert s['samples_below_limit'] == 0
    assert s['completion_s'] == pytest.approx(8.0, abs=1e-9)


def test_a_singular_reference_is_stopped_by_the_monitor(robot: Robot,
                                                        tmp_path: pathlib.Path) -> None:
    """TT2 crosses det_jd = 0: under `none` the monitor's latched stop ends the session."""
    path = write_pose_csv(tmp_path / 'tt2.csv', 'TT2')
    session, rows, s = run_session(robot, path)
    assert s['stops'] == 1 and not s['completed']
    assert 5.0 < s['first_stop_s'] < 16.0
    stop_k = next(k for k, r in enumerate(rows) if r.stop and r.t > 1.0)
    assert all(r.mode == 'halted' for r in rows[stop_k + 1:])
    # halted: the command holds still from the tick after the stop
    assert len({r.q_cmd for r in rows[stop_k + 1:]}) == 1
    assert rows[-1].t == pytest.approx(rows[stop_k].t + 0.5, abs=0.011)


def test_continue_after_stop_counts_every_latch(robot: Robot, tmp_path: pathlib.Path) -> None:
    path = write_pose_csv(tmp_path / 'tt2.csv', 'TT2')
    _, rows, s = run_session(robot, path, on_stop='continue')
    assert s['stops'] >= 1
    assert not any(r.mode == 'halted' for r in rows)
    edges = sum(1 for a, b in zip(rows, rows[1:]) if b.stop and not a.stop)
    assert s['stops'] == edges


def test_the_same_seed_gives_the_same_run(robot: Robot, tmp_path: pathlib.Path) -> None:
    path = write_pose_csv(tmp_path / 'tt5.csv', 'TT5', 0, 6)
    a = run_session(robot, path, seed=4)[2]
    b = run_session(robot, path, seed=4)[2]
    c = run_session(robot, path, seed=5)[2]
    for key in ('min_abs_det_jd', 'min_omega_deg', 'dev_x_max_mm'):
        assert a[key] == pytest.approx(b[key], rel=1e-9, abs=1e-12)
    assert a['dev_x_max_mm'] != pytest.approx(c['dev_x_max_mm'], rel=1e-6)


def test_scaling_follows_the_path_and_halts_at_the_limit(robot: Robot,
                                                         tmp_path: pathlib.Path) -> None:
    path = write_pose_csv(tmp_path / 'tt2.csv', 'TT2')
    ref = read_reference(path, robot)
    _, rows, s = run_session(robot, path, 'scaling')
    assert not s['completed']
    assert s['dev_q_max_mm'] > 1.0          # it fell behind the reference in time
    for r in rows:                          # ... but every command is on the reference's path
        if r.mode == 'halted':
            continue
        d = np.min(np.max(np.abs(ref.q - np.array(r.q_cmd)), axis=1))
        seg = np.max(np.abs(np.diff(ref.q, axis=0)))
        assert d <= seg + 1e-12


def test_moveit_scale_thresholds() -> None:
    from pr_singularity_monitor.contenders.scaling import moveit_scale

    assert moveit_scale(17.0, True) == 1.0
    assert moveit_scale(23.5, True) == pytest.approx(0.5)
    assert moveit_scale(30.0, True) == 0.0
    assert moveit_scale(30.0, False) == pytest.approx(0.5)      # leaving: upper 17 + 2 * 13
    assert moveit_scale(43.0, False) == 0.0
    assert moveit_scale(math.nan, False) == 0.0


def test_a_60_s_reference_simulates_in_bounded_time(robot: Robot, tmp_path: pathlib.Path) -> None:
    """Not a timing assertion: the tick count is bounded by the reference, then settles."""
    path = write_pose_csv(tmp_path / 'tt7.csv', 'TT7')
    _, rows, s = run_session(robot, path)
    assert s['completed'] and len(rows) <= int(round(35.0 / TICK)) + 1 + int(0.5 / TICK) + 1


# --- the command --------------------------------------------------------------------------


def test_simulate_writes_every_run_and_the_summary(tmp_path: pathlib.Path,
                                                   capsys: pytest.CaptureFixture) -> None:
    path = write_pose_csv(tmp_path / 'short.csv', 'TT7', 0, 3)
    out = tmp_path / 'out'
    assert main(['simulate', str(path), '--contender', 'none', '--contender', 'evader',
                 '--seeds', '2', '--compare', '--out', str(out)]) == 0
    for name in ('none', 'evader'):
        for seed in (0, 1):
            csv = out / 'short' / name / f'seed{seed}.csv'
            header = csv.read_text().splitlines()[0].split(',')
            assert header == list(CSV_COLUMNS)
            assert len(csv.read_text().splitlines()) > 300
    runs = json.loads((out / 'summary.json').read_text())['runs']
    assert len(runs) == 4
    keys = {'reference', 'contender', 'seed', 'plant', 'stops', 'first_stop_s',
            'samples_below_limit', 'loss_of_control', 'min_abs_det_jd', 'min_omega_deg',
            'dev_q_max_mm', 'dev_q_rms_mm', 'dev_x_max_mm', 'dev_x_max_deg', 'completed',
            'completion_s', 'qlim_violations', 'peak_cmd_speed_mm_s', 'motor_saturation_s',
            'oscillation_stop', 'step_us_p50', 'step_us_p99', 'step_us_max'}
    assert keys <= set(runs[0])
    assert (out / 'compare.md').read_text().count('| short.csv |') == 2
    assert (out / 'short.png').stat().st_size > 1000


@pytest.mark.parametrize('content, expected', [
    ('t_s,x_m,z_m,theta_rad,psi_rad\n0,0,0.7,0,0\n0.01,0,0.7,x,0\n', 'row 3'),
    ('t_s,x_m,z_m,theta_rad,psi_rad\n0,0,0.7,0,0\n0.02,0,0.7,0,0\n', 'row 3'),
    ('t_s,x_m,z_m,theta_rad,psi_rad\n0,0,0.7,0,0\n0.01,0.05,0.7,0,0\n',
     'row 3: the reference jumps'),
    ('time,x,z\n0,0,0.7\n', 'header'),
])
def test_a_bad_reference_is_refused_and_nothing_is_written(tmp_path: pathlib.Path,
                                                           capsys: pytest.CaptureFixture,
                                                           content: str, expected: str) -> None:
    good = write_pose_csv(tmp_path / 'good.csv', 'TT7', 0, 1)
    bad = tmp_path / 'bad.csv'
    bad.write_text(content)
    out = tmp_path / 'out'
    assert main(['simulate', str(good), str(bad), '--out', str(out)]) == 2
    err = capsys.readouterr().err
    assert 'bad.csv' in err and expected in err
    assert not out.exists()


def test_rows_past_the_strokes_are_reported_and_commands_past_them_counted(
        tmp_path: pathlib.Path, capsys: pytest.CaptureFixture, robot: Robot) -> None:
    path = write_pose_csv(tmp_path / 'tt7.csv', 'TT7', 0, 2)
    q = read_reference(path, robot).q
    lo = [round(float(np.min(q[:, 0])) + 0.001, 4), 0.45, 0.45, 0.45]
    out = tmp_path / 'out'
    assert main(['simulate', str(path), '--strokes', *map(str, lo), '1.1', '1.1', '1.1', '1.1',
                 '--out', str(out)]) == 0
    text = capsys.readouterr().out
    assert 'past the strokes' in text and '--strokes' in text
    run = json.loads((out / 'summary.json').read_text())['runs'][0]
    assert run['qlim_violations']['command'] > 0
    assert run['reference_past_strokes'] > 0


def test_references_of_every_kind_agree(robot: Robot, tmp_path: pathlib.Path) -> None:
    """A pose CSV, its q CSV and their ref_cart / ref_qinde files give the same lengths."""
    pose_csv = write_pose_csv(tmp_path / 'p.csv', 'TT7', 0, 2)
    ref = read_reference(pose_csv, robot)
    q_csv = tmp_path / 'q.csv'
    q_csv.write_text('t_s,q13_m,q23_m,q33_m,q42_m\n' + '\n'.join(
        ','.join([f'{k * TICK:.2f}'] + [repr(float(v)) for v in row])
        for k, row in enumerate(ref.q)) + '\n')
    cart = tmp_path / 'ref_cart_X.txt'
    cart.write_text('\r\n'.join(' '.join(repr(float(v)) for v in row) for row in ref.poses))
    qinde = tmp_path / 'ref_qinde_X.txt'
    qinde.write_text('\n'.join(' '.join(repr(float(v)) for v in row) for row in ref.q))
    for path in (q_csv, cart, qinde):
        other = read_reference(path, robot)
        assert np.allclose(other.q, ref.q, atol=1e-12)
        assert np.allclose(other.poses, ref.poses, atol=1e-9)
    with pytest.raises(BadReference, match='not a reference'):
        read_reference(tmp_path / 'whatever.txt', robot)
