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

"""The benchmark script runs and writes every field (timings are never asserted)."""

from __future__ import annotations

import json
import math
import pathlib

import numpy as np
from pr_singularity_monitor.cli import main
from pr_singularity_monitor.kinematics import Robot

BAGS = pathlib.Path(__file__).resolve().parent.parent / 'bags'


def test_bench_quick_writes_valid_json(tmp_path: pathlib.Path, capsys) -> None:
    out = tmp_path / 'bench.json'
    # live windows of 0.5 s, not 3 s: every field is written all the same (timings are never
    # asserted), and the eight windows cost 20 s less
    assert main(['bench', '--quick', '--live-s', '0.5', '--json', str(out),
                 '--bags', str(BAGS)]) == 0
    data = json.loads(out.read_text())
    assert set(data) >= {'machine', 'single_pose', 'callback', 'batch', 'live', 'forward',
                         'offline'}
    assert {'cores', 'cpu', 'python', 'numpy'} <= set(data['machine'])
    single = data['single_pose']
    assert {'ours_us_p50', 'newton_us_p50', 'newton_tol', 'newton_iterations_mean',
            'ratio'} <= set(single)
    assert single['newton_tol'] == 1e-7 and 1.0 <= single['newton_iterations_mean'] <= 30.0
    # same indices by both methods on this deterministic path (Newton converges quadratically
    # past its 1e-7 residual tolerance: measured 3.8e-13)
    assert single['max_abs_difference'] < 1e-9
    # the compiled core and the builders' Newton compiled the same way (issue 22's keys)
    assert {'compiled_us_p50', 'newton_cpp_us_p50', 'ratio_compiled',
            'compiled_python_call_us_p50'} <= set(single)
    assert single['compiled_us_p50'] > 0 and single['newton_cpp_us_p50'] > 0
    assert 1.0 <= single['newton_cpp_iterations_mean'] <= 30.0
    assert single['compiled_max_abs_difference_vs_newton'] < 1e-9
    # the baseline with a perfect warm start: every second call started at its answer, so it
    # took no step; the ceiling's kernel (legs + adjugate) is part of the closed form's cost
    assert single['newton_cpp_converged_calls'] == single['poses']
    assert 0 < single['newton_cpp_converged_us_p50']
    # the ceiling's kernels are parts of the closed form's work, the timer part of every figure
    # (<=: a coarse clock may round two of them alike)
    assert (0 < single['timer_us_p50'] <= single['legs_adjugate_us_p50']
            <= single['minimal_us_p50'] <= single['compiled_us_p50'])
    assert {'ratio_compiled_ceiling', 'ratio_compiled_net'} <= set(single)
    assert data['batch']['compiled_poses_per_s'] > 0
    callback = data['callback']
    assert {'us_per_pair_p50', 'us_per_pair_p99', 'single_pose_us_p50', 'echo_us_per_pair_p50',
            'python_core_us_per_pair_p50', 'ratio_vs_echo_p50'} <= set(callback)
    assert callback['core'] == 'compiled' and callback['python_core_stopped_at_end'] is False
    # the publishing share (a second pass of the same pairs) is part of the callbacks' cost
    assert 0 < callback['publish_us_per_pair_p50'] < callback['us_per_pair_p50']
    assert 0 < callback['echo_raw_publish_us_p50']
    assert {'full_speed_received_ratio', 'khz_extra_drops_percent_of_sent',
            'khz_extra_p99_ms', 'full_speed_received_ratio_rules_free'} <= set(data['vs_echo'])
    assert callback['pairs'] >= 1000 and callback['stopped_at_end'] is False
    live = data['live']
    assert {(r['node'], r['rate_hz']) for r in live} == {
        (node, rate) for node in ('echo', 'monitor', 'echo_publishing') for rate in (1000.0, 0.0)}
    assert {r['node'] for r in data['live_every_sample']} == {'monitor_every'}
    for r in live + data['live_every_sample']:
        assert {'sent', 'received', 'dropped', 'latency_ms', 'cpu_percent',
                'dropped_not_received_by_node', 'dropped_status_not_delivered'} <= set(r)
        assert {'p50', 'p99', 'max'} <= set(r['latency_ms'])
        assert r['sent'] > 0 and r['received'] > 0
        assert r['dropped'] == (r['dropped_not_received_by_node']
                                + r['dropped_status_not_delivered'])
        assert math.isfinite(r['cpu_percent'])
        # the echo's constant status says stop; the echo publishing like the monitor, a safe one
        if r['node'] == 'echo':
            assert r['received_with_stop'] == r['received']
        if r['node'] == 'echo_publishing':
            assert r['received_with_stop'] == 0
    assert {'ours_ms', 'multistart_ms', 'ratio_p50'} <= set(data['forward'])
    assert data['offline']['bags'] == 15
    contenders = data['contenders']
    for name in ('governor', 'evader', 'scaling', 'none'):
        for core in ('python', 'compiled'):
            row = contenders[f'{name}.{core}']
            assert 0 < row['p50_us'] <= row['p99_us'] <= row['max_us'] and row['steps'] > 0
    # the synthetic singular session: the governor goes on without a stop, none is stopped
    assert contenders['governor.compiled']['stops'] == 0
    assert contenders['none.compiled']['stops'] == 1
    assert contenders['simulate_60s_wall_s'] > 0
    assert 'machine:' in capsys.readouterr().out


def test_the_ceiling_kernel_computes_the_same_omega() -> None:
    """
    Omega from (theta_dot, psi_dot) of adj(dq/dX) alone, as Core.time_minimal computes it.

    w_i = (st psi_dot, theta_dot, ct psi_dot) / n_i, so w_i . w_j needs no sin or cos of
    theta; checked here against the indices' own Omega (atan2 of the 3-D axes).
    """
    robot = Robot.default()
    rng = np.random.default_rng(3)
    pairs = ((0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3))
    for _ in range(500):
        x = (rng.uniform(-0.2, 0.25), rng.uniform(0.6, 0.85), rng.uniform(-0.5, 0.5),
             rng.uniform(-0.5, 0.7))
        ind = robot.single.indices(*x)
        for k, (i, j) in enumerate(pairs):
            a, b = ind.x_dots[i][2:], ind.x_dots[j][2:]
            dot = abs(a[0] * b[0] + a[1] * b[1]) / (math.hypot(*a) * math.hypot(*b))
            # acos loses digits near 1 (small Omega: 1.7e-8 deg off at Omega 3e-5 deg, seen
            # here), far below any limit; a wrong formula is off by degrees
            assert abs(math.degrees(math.acos(min(1.0, dot))) - ind.omega_deg[k]) < 1e-6
