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
Benchmarks with a baseline measured in the same run (README: results and targets).

--quick finishes in under a minute; the full run takes a few minutes on 2 cores.
"""

from __future__ import annotations

import argparse
import json
import math
import pathlib
import time

from .common import load_robot
from ..bench.benchmarks import (
    bench_batch,
    bench_callback,
    bench_forward,
    bench_live,
    bench_offline,
    bench_single_pose,
    full_speed_spread,
    machine,
    versus_echo,
)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument('--quick', action='store_true', help='smaller sizes, about a minute')
    parser.add_argument('--json', metavar='OUT', help='also write the results as JSON')
    parser.add_argument('--live-s', type=float, default=None, metavar='S',
                        help='length of each live window over DDS (s; default 3 with --quick, '
                             '5 otherwise); shorter windows only for a smoke run')
    parser.add_argument('--bags', default='bags', help='shipped bags for the offline benchmark')
    parser.add_argument('--soak-s', type=float, default=0.0,
                        help='also run the live monitor at 1 kHz for this long (soak)')
    parser.add_argument('--false-stops', type=float, default=0.0, metavar='S',
                        help='also count false stops of a default monitor on a safe live stream '
                             'for S seconds')
    parser.add_argument('--faults', action='store_true',
                        help='also measure the fault-detection table (defaults and relaxed)')


def run(args: argparse.Namespace) -> int:
    robot = load_robot(args)
    t0 = time.perf_counter()
    out = {'machine': machine(), 'quick': args.quick, 'date': time.strftime('%Y-%m-%d')}
    out['single_pose'] = s = bench_single_pose(robot, args.quick)
    print(f"1. indices, one pose: ours p50 {s['ours_us_p50']:.1f} us | builders' Newton (floats, "
          f"tol {s['newton_tol']:g}, {s['newton_iterations_mean']:.2f} iterations per screw) "
          f"{s['newton_us_p50']:.1f} us (x{s['ratio']:.1f}) | scipy root cold "
          f"{s['scipy_root_cold_us_p50']:.1f} us (x{s['ratio_vs_scipy_cold']:.1f}) | "
          f"max |difference| {s['max_abs_difference']:.1e}")
    print(f"   compiled (C++, timed in C++): closed form {s['compiled_us_p50']:.2f} us | the "
          f"builders' Newton in C++ {s['newton_cpp_us_p50']:.2f} us "
          f"({s['newton_cpp_iterations_mean']:.2f} iterations per screw) = "
          f"x{s['ratio_compiled']:.1f}; through the Python binding "
          f"{s['compiled_python_call_us_p50']:.2f} us")
    print(f"   the builders' Newton in C++ with zero steps (warm start at the answer) "
          f"{s['newton_cpp_converged_us_p50']:.2f} us; the least this closed form computes for "
          f"det_jd and six Omega {s['minimal_us_p50']:.3f} us (legs and adjugate alone "
          f"{s['legs_adjugate_us_p50']:.3f} us; the timer {s['timer_us_p50']:.3f} us); without "
          f"the timer: ours x{s['ratio_compiled_net']:.1f}, ceiling "
          f"x{s['ratio_compiled_ceiling']:.1f} (target x10)")
    out['callback'] = c = bench_callback(robot, args.quick)
    print(f"   the monitor's two callbacks on a moving path: p50 {c['us_per_pair_p50']:.1f} us, "
          f"p99 {c['us_per_pair_p99']:.1f} us per pair = x{c['ratio_p50']:.1f} the bare "
          f"single-pose call ({c['single_pose_us_p50']:.1f} us); the echo node's callbacks "
          f"{c['echo_us_per_pair_p50']:.1f} us (monitor x{c['ratio_vs_echo_p50']:.1f}); "
          f"python core {c['python_core_us_per_pair_p50']:.1f} us "
          f"(x{c['python_core_ratio_vs_echo_p50']:.1f}); of the monitor's, filling and "
          f"publishing status and speed scale {c['publish_us_per_pair_p50']:.1f} us "
          f"(x{c['publish_ratio_vs_echo_p50']:.1f} the echo with every rule free; target x2); "
          f"the echo's publish as pre-serialised bytes {c['echo_raw_publish_us_p50']:.1f} us")
    out['batch'] = b = bench_batch(robot, args.quick)
    print(f"2. batch of {b['poses']}: {b['vectorised_poses_per_s']:.3g} poses/s vectorised | "
          f"{b['loop_poses_per_s']:.3g} poses/s Python loop (x{b['ratio']:.1f}) | compiled "
          f"{b['compiled_poses_per_s']:.3g} poses/s ({b['compiled_threads']} threads; best of 3, "
          f"first call {b['compiled_first_call_poses_per_s']:.3g})")
    rates = [1000.0, 0.0] if args.quick else [120.0, 1000.0, 2000.0, 0.0]
    duration = args.live_s if args.live_s is not None else 3.0 if args.quick else 5.0
    # beside the echo and the monitor at each rate: the echo doing the monitor's publishing
    # (every rule free)
    out['live'] = live = bench_live(rates, duration, nodes=('echo', 'monitor', 'echo_publishing'))
    # the other falling-behind policy (judge every sample), beside the default: its own key
    out['live_every_sample'] = every = bench_live(rates, duration, nodes=('monitor_every',))
    if not args.quick:        # the Python reference core live, beside the compiled default
        out['live_python_core'] = bench_live([1000.0, 0.0], duration, nodes=('monitor_python',))
        every = every + out['live_python_core']
    out['vs_echo'] = versus_echo(live)
    if not args.quick:        # two more interleaved full-speed windows of the three: the spread
        again = [bench_live([0.0], duration, nodes=('echo', 'monitor', 'echo_publishing'))
                 for _ in range(2)]
        out['full_speed_repeats'] = again
        out['vs_echo']['full_speed_spread'] = full_speed_spread([live] + again)
    for r in live + every:
        label = 'max' if r['rate_hz'] == 0 else f"{r['rate_hz']:.0f} Hz"
        print(f"3. live {r['node']:13s} over DDS, {label}: sent {r['sent']} "
              f"({r['achieved_hz']:.0f}/s), statuses {r['received']}, not received by the node "
              f"{r['dropped_not_received_by_node']}, status lost "
              f"{r['dropped_status_not_delivered']}, latency p50 {r['latency_ms']['p50']:.2f} ms "
              f"p99 {r['latency_ms']['p99']:.2f} ms max {r['latency_ms']['max']:.2f} ms, CPU "
              f"{r['cpu_percent']:.0f}%")
    v = out['vs_echo']
    if v:
        print(f"   vs echo: full speed x{v.get('full_speed_received_ratio', math.nan):.2f} "
              f'received (target >= 0.9); 1 kHz extra drops '
              f"{v.get('khz_extra_drops_percent_of_sent', math.nan):+.1f}% of sent (<= 1%), "
              f"extra p99 {v.get('khz_extra_p99_ms', math.nan):+.2f} ms (<= 1 ms); the echo "
              "doing the monitor's publishing (every rule free) at full speed "
              f"x{v.get('full_speed_received_ratio_rules_free', math.nan):.2f}")
    if 'full_speed_spread' in v:
        spread = v['full_speed_spread']
        print('   full speed over three windows: monitor ' + ', '.join(
            f'x{r:.2f}' for r in spread['full_speed_received_ratio']) + '; every rule free ' +
            ', '.join(f'x{r:.2f}' for r in spread['full_speed_received_ratio_rules_free']))
    out['forward'] = f = bench_forward(robot, args.quick)
    print(f"4. forward(q), compiled polish: median {f['ours_ms']['p50']:.2f} ms p99 "
          f"{f['ours_ms']['p99']:.2f} ms (numpy reference {f['python_core_ms']['p50']:.2f} ms) | "
          f"multistart {f['multistart_ms']['p50']:.1f} ms (x{f['ratio_p50']:.1f}); solutions "
          f"{f['solutions_ours']} vs {f['solutions_multistart']}")
    out['offline'] = o = bench_offline(pathlib.Path(args.bags))
    print(f"5. analyze + calibrate + verify over {o['bags']} bags: {o['wall_s']:.2f} s")
    from ..bench.contenders import bench_contenders, describe
    out['contenders'] = k = bench_contenders(robot, args.quick)
    print('6. ' + '\n'.join(describe(k)))
    if args.soak_s > 0:
        out['soak'] = bench_live([1000.0], args.soak_s, nodes=('monitor',))
        print(f"soak {args.soak_s:.0f} s at 1 kHz: {out['soak'][0]}")
    if args.false_stops > 0:
        from ..bench.failsafe import false_stop_rate
        out['false_stops'] = fs = false_stop_rate(args.false_stops)
        print(f"false stops of the defaults on a safe stream: {fs['false_stops']} in "
              f"{args.false_stops:.0f} s ({fs['per_minute']:.1f} per minute)")
    if args.faults:
        from ..bench.failsafe import fault_table
        out['faults'] = rows = fault_table(str(pathlib.Path(args.bags) / 'TT6'))
        for r in rows:
            latency = '-' if r['latency_ms'] is None else f"{r['latency_ms']:.0f} ms"
            print(f"fault {r['fault']} ({r['profile']}): {latency}, {r['reason']}"
                  f"{', stopped before the fault' if r['stopped_before_fault'] else ''}")
    m = out['machine']
    print(f"machine: {m['cores']} cores, {m['cpu']}, Python {m['python']}, numpy {m['numpy']}; "
          f'total {time.perf_counter() - t0:.1f} s')
    if args.json:
        pathlib.Path(args.json).write_text(json.dumps(out, indent=2))
    return 0
