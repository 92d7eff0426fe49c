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
Benchmarks (`bench`): the project's figure next to a baseline measured in the same run.

Never run by the tests for timing; a smoke test only checks that `bench --quick` writes every
field. `python -m pr_singularity_monitor.bench.benchmarks publish RATE DURATION` is the
publisher process of the live benchmark; bench/echo.py its baseline node.
"""

from __future__ import annotations

import math
import os
import pathlib
import platform
import subprocess
import sys
import tempfile
import time
import typing

import numpy as np

from .baseline import FloatNewton, indices_from_ots, root_ots
from ..kinematics import Robot
from ..sim.trajectories import BY_NAME

POSE_TOPIC = 'mocap/platform/pose'      # relative, as the monitor's defaults (namespace-movable)
JOINT_STATES_TOPIC = 'joint_states'


def machine() -> dict[str, typing.Any]:
    model = 'unknown'
    try:
        for line in pathlib.Path('/proc/cpuinfo').read_text().splitlines():
            if line.startswith('model name'):
                model = line.split(':', 1)[1].strip()
                break
    except OSError:
        pass
    return {'cores': os.cpu_count(), 'cpu': model, 'python': platform.python_version(),
            'numpy': np.__version__, 'platform': platform.platform()}


def _percentiles(samples: typing.Sequence[float]) -> dict[str, float]:
    arr = np.asarray(samples, dtype=float)
    return {'p50': float(np.percentile(arr, 50)), 'p99': float(np.percentile(arr, 99)),
            'max': float(np.max(arr))}


def moving_path(n: int | None, rate_hz: float = 120.0) -> np.ndarray:
    """
    Return n poses of the TT6 reference sampled at rate_hz (cycled; None: one pass, whole).

    A moving platform (branch tracking iterates).
    """
    ref = BY_NAME['TT6'].poses()
    t = np.arange(len(ref)) * 0.1
    fine_t = np.arange(0, t[-1], 1 / rate_hz)
    if n is not None:
        fine_t = np.resize(fine_t, n)                  # cycles for long runs
    return np.column_stack([np.interp(fine_t, t, ref[:, i]) for i in range(4)])


def bench_single_pose(robot: Robot, quick: bool) -> dict[str, typing.Any]:
    """
    1. Time the indices of one pose by three methods over the same moving poses.

    Our closed form vs the builders' method written fairly (plain-float Newton per OTS at their
    tolerance 1e-7 and 30 iterations, warm-started), and scipy's root from a cold start, over the
    same moving poses (TT6 at 120 Hz).
    """
    poses = moving_path(300 if quick else 1800).tolist()
    newton = FloatNewton(robot)
    ours, fair, cold, diff = [], [], [], 0.0
    for k, pose in enumerate(poses):
        t0 = time.perf_counter()
        one = robot.single.indices(*pose)
        ours.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        det, omega = newton.indices(*pose)
        fair.append(time.perf_counter() - t0)
        if k % (10 if quick else 5) == 0:
            arr = np.array(pose)
            t0 = time.perf_counter()
            indices_from_ots(robot, arr, root_ots(robot, arr))
            cold.append(time.perf_counter() - t0)
        diff = max(diff, max(abs(a - b) for a, b in zip(one.omega_deg, omega)),
                   abs(one.det_jd - det))
    o, w, c = _percentiles(ours), _percentiles(fair), _percentiles(cold)
    out = {'poses': len(poses), 'ours_us_p50': o['p50'] * 1e6, 'ours_us_p99': o['p99'] * 1e6,
           'newton_us_p50': w['p50'] * 1e6, 'newton_us_p99': w['p99'] * 1e6,
           'newton_tol': newton.tol, 'newton_max_iterations': newton.max_iter,
           'newton_iterations_mean': float(np.mean(newton.iterations)),
           'ratio': w['p50'] / o['p50'], 'scipy_root_cold_us_p50': c['p50'] * 1e6,
           'ratio_vs_scipy_cold': c['p50'] / o['p50'], 'max_abs_difference': diff,
           'targets': {'ratio': 10.0, 'difference': 1e-9, 'ratio_compiled': 10.0}}
    out.update(_single_pose_compiled(robot, np.asarray(poses)))
    return out


def _single_pose_compiled(robot: Robot, poses: np.ndarray) -> dict[str, typing.Any]:
    """
    Time the compiled core on the same poses.

    Each call is timed inside C++ (the library as a C++ node calls it) and through the Python
    binding (what the monitor pays), next to the builders' Newton compiled the same way (per OTS,
    tolerance 1e-7, at most 30 iterations, warm-started along the path; det_jd from the same closed
    form).
    """
    from ..monitoring.arithmetic import load_compiled

    module = load_compiled()
    g = robot.geometry
    core = module.Core(g.base_points, g.platform_points)
    core.time_indices(poses[:50])                     # warm the caches
    ours = core.time_indices(poses)
    via_python = []
    for x, z, th, ps in poses.tolist():
        t0 = time.perf_counter()
        core.indices(x, z, th, ps)
        via_python.append(time.perf_counter() - t0)
    newton = module.NewtonBaseline(g.base_points, g.platform_points, 1e-7, 30)
    newton.run(poses[:50])
    newton.reset()
    secs, det, omega, steps = newton.run(poses)
    # the same method with a perfect warm start: each pose twice, the second call timed (zero
    # Newton steps), what its steps cost apart from the rest
    newton.reset()
    twice, _, _, twice_steps = newton.run(np.repeat(poses, 2, axis=0))
    converged = twice[1::2][twice_steps[1::2] == 0]
    # the ceiling of target x10: the least this closed form computes for what the baseline
    # outputs (det_jd and six Omega), its legs and adjugate alone, and the timer's own cost,
    # which every figure timed in C++ carries (taken off both sides of the ceiling)
    for timing in (core.time_minimal, core.time_legs_adjugate, core.time_nothing):
        timing(poses[:50])
    minimal, legs = core.time_minimal(poses), core.time_legs_adjugate(poses)
    timer = core.time_nothing(poses)
    ref = core.indices_batch(poses)
    diff = max(float(np.max(np.abs(omega - ref['omega_deg']))),
               float(np.max(np.abs(det - ref['det_jd']))))
    # a straight path from a safe pose through the unsafe one of the tests and on to
    # |det_jd| 8.4e-4 and Omega_34 0.02 deg: how both methods fare near a singularity
    safe = np.array([0.1, 0.7, 0.0, 0.0])
    unsafe = np.array([0.087, 0.705, math.radians(-3.93), math.radians(3.38)])
    near = safe + np.linspace(0.0, 3.0, 3000)[:, None] * (unsafe - safe)
    newton.reset()
    _, near_det, near_omega, near_steps = newton.run(near)
    near_ref = core.indices_batch(near)
    o, n, v = _percentiles(ours), _percentiles(secs), _percentiles(via_python)
    floor = _percentiles(converged)['p50'] if converged.size else math.nan
    legs_p50, min_p50 = _percentiles(legs)['p50'], _percentiles(minimal)['p50']
    timer_p50 = _percentiles(timer)['p50']
    return {'near_singular_poses': len(near),
            'near_singular_omega_min_deg': float(np.min(near_ref['omega_min_deg'])),
            'near_singular_max_abs_difference_deg': float(np.max(np.abs(
                near_omega - near_ref['omega_deg']))),
            'near_singular_newton_steps_max': int(np.max(near_steps)),
            'compiled_us_p50': o['p50'] * 1e6, 'compiled_us_p99': o['p99'] * 1e6,
            'compiled_python_call_us_p50': v['p50'] * 1e6,
            'newton_cpp_us_p50': n['p50'] * 1e6, 'newton_cpp_us_p99': n['p99'] * 1e6,
            'newton_cpp_iterations_mean': float(np.mean(steps)) / 4.0,
            'ratio_compiled': n['p50'] / o['p50'],
            'newton_cpp_converged_us_p50': floor * 1e6,
            'newton_cpp_converged_calls': int(converged.size),
            'timer_us_p50': timer_p50 * 1e6,
            'legs_adjugate_us_p50': legs_p50 * 1e6,
            'minimal_us_p50': min_p50 * 1e6,
            # the ratios with the timer's cost taken off both sides: ours, and the best any
            # implementation of this closed form could reach
            'ratio_compiled_net': _net_ratio(n['p50'], o['p50'], timer_p50),
            'ratio_compiled_ceiling': _net_ratio(n['p50'], min_p50, timer_p50),
            'compiled_max_abs_difference_vs_newton': diff}


def _net_ratio(baseline_s: float, ours_s: float, timer_s: float) -> float:
    """Return baseline / ours with the timer's own cost taken off both (NaN if nothing is left)."""
    return (baseline_s - timer_s) / (ours_s - timer_s) if ours_s > timer_s else math.nan


def bench_callback(robot: Robot, quick: bool) -> dict[str, typing.Any]:
    """
    Time the monitor node's own two subscription callbacks.

    The callbacks (one joint state + one pose) are called directly on a moving path with live
    stamps, defaults (pose_source both), real publishers; and the bare single-pose indices call in
    the same run.
    """
    import tempfile

    import rclpy
    from geometry_msgs.msg import PoseStamped
    from rclpy.context import Context
    from rclpy.parameter import Parameter
    from rclpy.serialization import serialize_message
    from sensor_msgs.msg import JointState

    from ..kinematics import quaternion_from_angles
    from ..nodes.monitor import MonitorNode

    n = 1000 if quick else 5000
    # TT6 at 10 kHz: about the pace of the live stamps the pairs get here (one per 0.1 ms or
    # more), and 5,000 samples do not reach its end (one 120 Hz sample per pair moved ~80 times
    # too fast, and where the path wrapped a glitch stop latched for the rest of the run)
    poses = moving_path(n, 1e4)
    qs = robot.inverse(poses)
    pose_msgs, joint_msgs = [], []
    for x, q in zip(poses, qs):
        p = PoseStamped()
        p.header.frame_id = 'mocap'
        p.pose.position.x, p.pose.position.z = float(x[0]), float(x[1])
        (p.pose.orientation.x, p.pose.orientation.y, p.pose.orientation.z,
         p.pose.orientation.w) = (float(v) for v in quaternion_from_angles(x[2], x[3]))
        j = JointState()
        j.name = ['q13', 'q23', 'q33', 'q42']
        j.position = [float(v) for v in q]
        pose_msgs.append(p)
        joint_msgs.append(j)
    from .echo import EchoNode

    context = Context()
    rclpy.init(context=context)
    state = tempfile.TemporaryDirectory(prefix='pr-monitor-bench-')
    per_core, stopped, publishing, echo_raw = {}, {}, [], []
    try:
        # each core on a fresh node; then the compiled core once more with its publishing timed
        # on its own (the wrapper stays out of the headline pass)
        for core, timed in (('compiled', False), ('python', False), ('compiled', True)):
            node = MonitorNode(context=context, parameter_overrides=[
                Parameter('state_file', value=f'{state.name}/state-{core}-{timed}.json'),
                Parameter('core', value=core)])
            try:
                if timed:
                    node._publish_status = _timed(node._publish_status, publishing)
                    _callback_pass(node, pose_msgs, joint_msgs, publishing)
                else:
                    per_core[core] = _callback_pass(node, pose_msgs, joint_msgs)
                    stopped[core] = node.core.latch.stopped
            finally:
                node.destroy_node()
        echo = EchoNode(context=context)
        try:
            # the same pairs, the echo's callbacks
            echo_pair = _callback_pass(echo, pose_msgs, joint_msgs, restamp=False)
            # the echo written with pre-serialised bytes (rclpy publishes them as they are)
            raw = serialize_message(echo.status)
            for _ in range(n):
                t0 = time.perf_counter()
                echo.pub.publish(raw)
                echo_raw.append(time.perf_counter() - t0)
        finally:
            echo.destroy_node()
    finally:
        context.try_shutdown()
        state.cleanup()
    pair = per_core['compiled']
    single = []
    for x in poses[: min(n, 2000)].tolist():
        t0 = time.perf_counter()
        robot.single.indices(*x)
        single.append(time.perf_counter() - t0)
    p, s1 = _percentiles(pair), _percentiles(single)
    py, e = _percentiles(per_core['python']), _percentiles(echo_pair)
    pub, raw_pub = _percentiles(publishing), _percentiles(echo_raw)
    return {'pairs': n, 'core': 'compiled', 'us_per_pair_p50': p['p50'] * 1e6,
            'us_per_pair_p99': p['p99'] * 1e6,
            'python_core_us_per_pair_p50': py['p50'] * 1e6,
            'python_core_us_per_pair_p99': py['p99'] * 1e6,
            'echo_us_per_pair_p50': e['p50'] * 1e6, 'echo_us_per_pair_p99': e['p99'] * 1e6,
            'ratio_vs_echo_p50': p['p50'] / e['p50'],
            # filling and publishing the status and the speed scale alone (a second pass): the
            # ratio the callbacks would have if every rule and index cost nothing
            'publish_us_per_pair_p50': pub['p50'] * 1e6,
            'publish_ratio_vs_echo_p50': pub['p50'] / e['p50'],
            # the echo's one publish as pre-serialised bytes: a fair echo, if ours published bytes
            'echo_raw_publish_us_p50': raw_pub['p50'] * 1e6,
            'python_core_ratio_vs_echo_p50': py['p50'] / e['p50'],
            'single_pose_us_p50': s1['p50'] * 1e6, 'ratio_p50': p['p50'] / s1['p50'],
            'stopped_at_end': stopped['compiled'], 'python_core_stopped_at_end': stopped['python'],
            'targets': {'ratio_p50': 5.0, 'ratio_vs_echo_p50': 2.0}}


def _callback_pass(node: typing.Any, pose_msgs: list, joint_msgs: list,
                   spent: list[float] | None = None, restamp: bool = True) -> list[float]:
    """
    Call a node's two callbacks on each pair; return the seconds each pair took.

    restamp: give both messages the present as stamp first (the monitor judges their age); with
    spent, a new entry per pair for the timed publishing to add to.
    """
    pair: list[float] = []
    for pm, jm in zip(pose_msgs, joint_msgs):
        if restamp:
            sec, nsec = divmod(time.time_ns(), 1_000_000_000)
            jm.header.stamp.sec, jm.header.stamp.nanosec = sec, nsec
            pm.header.stamp.sec, pm.header.stamp.nanosec = sec, nsec
        if spent is not None:
            spent.append(0.0)
        t0 = time.perf_counter()
        node.on_joint_state(jm)
        node.on_pose(pm)
        pair.append(time.perf_counter() - t0)
    return pair


def _timed(publish: typing.Callable[..., None],
           spent: list[float]) -> typing.Callable[..., None]:
    """Wrap the node's status publishing: add its time to the newest entry of spent."""
    def timed(*args: typing.Any) -> None:
        t0 = time.perf_counter()
        try:
            publish(*args)
        finally:
            spent[-1] += time.perf_counter() - t0
    return timed


def bench_batch(robot: Robot, quick: bool) -> dict[str, typing.Any]:
    """
    2. Vectorised indices over N poses vs a Python loop of the single-pose call.

    The numpy and the compiled batch each run three times, the best kept (the first call of
    either also pays the page faults of its fresh output arrays: reported beside it).
    """
    n = 100_000 if quick else 1_000_000
    rng = np.random.default_rng(0)
    poses = np.column_stack([rng.uniform(-0.2, 0.25, n), rng.uniform(0.6, 0.85, n),
                             rng.uniform(-0.5, 0.5, n), rng.uniform(-0.5, 0.7, n)])

    def best_of_3(run: typing.Callable[[], typing.Any]) -> tuple[float, float]:
        times = []
        for _ in range(3):
            t0 = time.perf_counter()
            run()
            times.append(time.perf_counter() - t0)
        return min(times), times[0]

    vec, vec_first = best_of_3(lambda: robot.indices(poses, screws=False))
    m = 5_000 if quick else 20_000
    t0 = time.perf_counter()
    for pose in poses[:m].tolist():
        robot.single.indices(*pose)
    loop = time.perf_counter() - t0
    from ..monitoring.arithmetic import load_compiled

    core = load_compiled().Core(robot.geometry.base_points, robot.geometry.platform_points)
    core.indices_batch(poses[:1000])
    compiled, compiled_first = best_of_3(lambda: core.indices_batch(poses))
    return {'poses': n, 'vectorised_poses_per_s': n / vec, 'loop_poses_per_s': m / loop,
            'vectorised_first_call_poses_per_s': n / vec_first,
            'ratio': (n / vec) / (m / loop), 'compiled_poses_per_s': n / compiled,
            'compiled_first_call_poses_per_s': n / compiled_first,
            'compiled_threads': core.batch_threads(n),
            'targets': {'poses_per_s': 1_000_000, 'compiled_poses_per_s': 5_000_000}}


def bench_forward(robot: Robot, quick: bool) -> dict[str, typing.Any]:
    """
    4. forward(q) per call vs a dense multistart Newton oracle.

    With the compiled core's polish (the monitor's default) and the numpy reference.
    """
    rng = np.random.default_rng(1)
    count = 20 if quick else 100
    qs = robot.inverse(np.column_stack([rng.uniform(-0.2, 0.25, count),
                                        rng.uniform(0.6, 0.85, count),
                                        rng.uniform(-0.5, 0.5, count),
                                        rng.uniform(-0.5, 0.7, count)]))
    ours, reference, oracle, found, found_reference, oracle_found = [], [], [], 0, 0, 0
    for q in qs:
        t0 = time.perf_counter()
        sol = robot.forward(q, core='compiled')
        ours.append(time.perf_counter() - t0)
        found += len(sol.poses)
        t0 = time.perf_counter()
        found_reference += len(robot.forward(q).poses)
        reference.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        oracle_found += len(multistart_forward(robot, q, 300))
        oracle.append(time.perf_counter() - t0)
    o, p, r = _percentiles(ours), _percentiles(reference), _percentiles(oracle)
    return {'calls': count, 'core': 'compiled', 'ours_ms': {k: v * 1e3 for k, v in o.items()},
            'python_core_ms': {k: v * 1e3 for k, v in p.items()},
            'multistart_ms': {k: v * 1e3 for k, v in r.items()},
            'ratio_p50': r['p50'] / o['p50'], 'solutions_ours': found,
            'solutions_python_core': found_reference,
            'solutions_multistart': oracle_found, 'targets': {'median_ms': 5.0}}


def multistart_forward(robot: Robot, q: np.ndarray, starts: int,
                       seed: int = 2) -> list[np.ndarray]:
    """
    Slow oracle: Newton from many random starts over the whole configuration space.

    It serves the completeness test and the forward benchmark's baseline.
    """
    rng = np.random.default_rng(seed)
    x = np.column_stack([rng.uniform(-0.7, 0.7, starts), rng.uniform(-1.3, 1.3, starts),
                         rng.uniform(-math.pi, math.pi, starts),
                         rng.uniform(-math.pi, math.pi, starts)])
    with np.errstate(all='ignore'):
        for _ in range(40):
            a = robot.dq_dx(x)
            ok = np.isfinite(a).all(axis=(1, 2)) & (np.abs(np.linalg.det(a)) > 1e-12)
            step = np.zeros_like(x)
            step[ok] = np.linalg.solve(a[ok], (robot.inverse(x[ok]) - q)[..., None])[..., 0]
            norm = np.max(np.abs(step), axis=1, keepdims=True)
            x = x - step * np.minimum(1.0, 0.3 / np.maximum(norm, 1e-300))
        res = np.max(np.abs(robot.inverse(x) - q), axis=1)
    out: list[np.ndarray] = []
    for p in x[np.isfinite(res) & (res < 1e-10)]:
        p = p.copy()
        p[2:] = (p[2:] + math.pi) % (2 * math.pi) - math.pi
        if all(np.max(np.abs(p - o)) > 1e-6 for o in out):
            out.append(p)
    return out


def bench_offline(bags: pathlib.Path) -> dict[str, typing.Any]:
    """5. analyze + calibrate + verify over the shipped bags: wall time."""
    from ..analysis.analyze import analyze
    from ..analysis.calibration import calibrate, verify
    from ..analysis.minima import trajectory_minima
    from ..analysis.recording import load_recording
    from ..monitoring.decision import Limits

    robot = Robot.default()
    t0 = time.perf_counter()
    every = sorted(p for p in bags.iterdir() if (p / 'metadata.yaml').is_file())
    analyses = {p.name: analyze(load_recording(p), robot, Limits()) for p in every}
    tt = [trajectory_minima(a) for n, a in analyses.items() if n.startswith('TT')]
    cal = calibrate(tt)
    vt = [trajectory_minima(a) for n, a in analyses.items() if n.startswith('VT')]
    verify(vt, cal.det_jd_limit, cal.omega_limit_deg, cal.n_test)
    wall = time.perf_counter() - t0
    return {'bags': len(every), 'wall_s': wall, 'targets': {'wall_s': 10.0}}


def _cpu_seconds(pid: int) -> float:
    fields = pathlib.Path(f'/proc/{pid}/stat').read_text().rsplit(')', 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf('SC_CLK_TCK')


def _rss_mb(pid: int) -> float:
    for line in pathlib.Path(f'/proc/{pid}/status').read_text().splitlines():
        if line.startswith('VmRSS:'):
            return int(line.split()[1]) / 1024
    return math.nan


def stop_process(proc: subprocess.Popen, timeout_s: float = 10.0) -> None:
    """
    SIGTERM a node process, SIGKILL it if it does not exit in time.

    One that ignores SIGTERM must not outlive the run.
    """
    if proc.poll() is None:
        proc.terminate()
        try:
            proc.wait(timeout=timeout_s)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait(timeout=timeout_s)


def _start_node(node: str, lib: pathlib.Path, state_file: str) -> subprocess.Popen:
    """
    Start the node under test as its own process.

    The monitor with its defaults (a private state file; /diagnostics every 0.2 s so that its input
    count can be read right after the window), or the echo node.
    """
    if node.startswith('monitor'):
        cmd = [str(lib / 'monitor'), '--ros-args', '-p', f'state_file:={state_file}',
               '-p', 'diagnostics_period_s:=0.2', '--log-level', 'error']
        if node == 'monitor_every':          # the lossless policy: every sample is judged
            cmd[2:2] = ['-p', 'sensor_qos_reliable:=true', '-p', 'sensor_qos_depth:=10000']
        if node == 'monitor_python':         # the same defaults on the Python reference core
            cmd[2:2] = ['-p', 'core:=python']
    else:
        cmd = [sys.executable, '-m', 'pr_singularity_monitor.bench.echo', '--ros-args',
               '--log-level', 'error']
        if node == 'echo_publishing':        # the monitor's publishing with every rule free
            cmd[4:4] = ['-p', 'publish_like_monitor:=true']
    return subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)


def bench_live(rates: typing.Sequence[float], duration_s: float,
               nodes: typing.Sequence[str] = ('echo', 'monitor')) -> list[dict[str, typing.Any]]:
    """
    3. Run each node as a process, fed by a publisher process over DDS on loopback.

    The publisher sends a moving path (poses + joint states, live stamps); a probe here records
    every status. Nodes: "echo" (the baseline), "monitor" (its defaults: the newest sample),
    "monitor_every" (judging every sample: reliable, deep input queues, the replay/CI policy).
    Latency = probe receipt - pose stamp. CPU of the node over the publisher's window only. Drops
    split into samples the node never received (its own input count, from /diagnostics) and
    statuses that did not reach the probe.
    """
    import rclpy
    from diagnostic_msgs.msg import DiagnosticArray
    from rclpy.context import Context
    from rclpy.executors import SingleThreadedExecutor

    from pr_singularity_monitor_msgs.msg import SingularityStatus

    from ..nodes.monitor import DIAGNOSTICS_TOPIC, STATUS_TOPIC
    from ..nodes.qos import DIAGNOSTICS_QOS, STATUS_QOS

    lib = _tool_dir()
    results = []
    for rate in rates:
        for node in nodes:
            state = tempfile.TemporaryDirectory(prefix='pr-monitor-bench-')
            proc = _start_node(node, lib, f'{state.name}/state.json')
            context = Context()
            rclpy.init(context=context)
            probe = rclpy.create_node('bench_probe', context=context)
            got: list[float] = []
            got_at: list[float] = []
            received = {'poses': None}
            window = {'open': False, 'stops': 0}

            def on_status(m: typing.Any) -> None:
                now = time.time()
                if window['open']:
                    got.append(now - (m.header.stamp.sec + m.header.stamp.nanosec * 1e-9))
                    got_at.append(now)
                    window['stops'] += bool(m.stop)

            def on_diag(m: typing.Any) -> None:
                for st in m.status:
                    for kv in st.values:
                        if kv.key == 'poses_received_total':
                            received['poses'] = int(kv.value)

            probe.create_subscription(SingularityStatus, STATUS_TOPIC, on_status,
                                      STATUS_QOS)
            probe.create_subscription(DiagnosticArray, DIAGNOSTICS_TOPIC, on_diag, DIAGNOSTICS_QOS)
            executor = SingleThreadedExecutor(context=context)
            executor.add_node(probe)
            deadline = time.monotonic() + 20
            while received['poses'] is None and time.monotonic() < deadline:
                executor.spin_once(timeout_sec=0.05)
            before = received['poses'] or 0
            publisher = subprocess.Popen(
                [sys.executable, '-m', 'pr_singularity_monitor.bench.benchmarks', 'publish',
                 str(rate), str(duration_s)], stdout=subprocess.PIPE, stderr=subprocess.DEVNULL,
                text=True)
            while publisher.stdout and not publisher.stdout.readline().startswith('start'):
                if publisher.poll() is not None:
                    break
            window['open'] = True
            cpu0, t0 = _cpu_seconds(proc.pid), time.monotonic()
            rss = [(0.0, _rss_mb(proc.pid))]
            next_rss = t0 + max(duration_s / 20, 1.0)
            line = ''
            while publisher.poll() is None and time.monotonic() - t0 < duration_s + 30:
                executor.spin_once(timeout_sec=0.005)
                if time.monotonic() >= next_rss:
                    rss.append((round(time.monotonic() - t0, 1), _rss_mb(proc.pid)))
                    next_rss += max(duration_s / 20, 1.0)
            cpu, elapsed = _cpu_seconds(proc.pid) - cpu0, time.monotonic() - t0
            line = (publisher.stdout.read() or '') if publisher.stdout else ''
            sent = next((int(w) for w in reversed(line.split()) if w.isdigit()), 0)
            # Late statuses and the node's final input count: wait until both stop growing
            # (a node judging every sample may still work through its backlog), at most 15 s.
            drain_end, settled, last = time.monotonic() + 15.0, time.monotonic(), None
            while time.monotonic() < drain_end and time.monotonic() - settled < 0.6:
                executor.spin_once(timeout_sec=0.01)
                if (len(got), received['poses']) != last:
                    last, settled = (len(got), received['poses']), time.monotonic()
            window['open'] = False
            node_rx = (received['poses'] or 0) - before
            stop_process(proc)
            executor.shutdown()
            probe.destroy_node()
            context.try_shutdown()
            state.cleanup()
            lat = _percentiles(got) if got else {'p50': math.nan, 'p99': math.nan, 'max': math.nan}
            results.append({
                'node': node, 'rate_hz': rate, 'sent': sent, 'received': len(got),
                'received_with_stop': window['stops'], 'dropped': sent - len(got),
                'dropped_not_received_by_node': sent - node_rx,
                'dropped_status_not_delivered': node_rx - len(got),
                'achieved_hz': sent / max(duration_s, 1e-9),
                'latency_ms': {k: v * 1e3 for k, v in lat.items()},
                'cpu_percent': 100.0 * cpu / max(elapsed, 1e-9), 'rss_mb_over_time': rss,
                'latency_p99_ms_by_window': _windows(got_at, got, duration_s)})
    return results


def versus_echo(live: list[dict[str, typing.Any]], node: str = 'monitor') -> dict[str, typing.Any]:
    """
    Judge the issue's live targets as ratios of one run.

    Full speed: the monitor's received statuses >= 0.9 x the echo's; at 1 kHz: drops <= the echo's
    + 1 % of sent and p99 latency <= the echo's + 1 ms. With an "echo_publishing" row: its
    full-speed ratio too, the most a monitor with every rule free could reach.
    """
    by = {(r['node'], r['rate_hz']): r for r in live}
    out: dict[str, typing.Any] = {}
    full_m, full_e = by.get((node, 0.0)), by.get(('echo', 0.0))
    if full_m and full_e:
        out['full_speed_received_ratio'] = full_m['received'] / max(full_e['received'], 1)
        out['full_speed_met'] = out['full_speed_received_ratio'] >= 0.9
    full_p = by.get(('echo_publishing', 0.0))
    if full_p and full_e:
        out['full_speed_received_ratio_rules_free'] = (full_p['received']
                                                       / max(full_e['received'], 1))
    k_m, k_e = by.get((node, 1000.0)), by.get(('echo', 1000.0))
    if k_m and k_e:
        out['khz_extra_drops_percent_of_sent'] = 100.0 * (
            k_m['dropped'] / max(k_m['sent'], 1) - k_e['dropped'] / max(k_e['sent'], 1))
        out['khz_drops_met'] = out['khz_extra_drops_percent_of_sent'] <= 1.0
        out['khz_extra_p99_ms'] = k_m['latency_ms']['p99'] - k_e['latency_ms']['p99']
        out['khz_p99_met'] = out['khz_extra_p99_ms'] <= 1.0
    return out


def full_speed_spread(windows: list[list[dict[str, typing.Any]]]) -> dict[str, list[float]]:
    """
    Full-speed ratios of each set of interleaved windows (echo, monitor, echo_publishing).

    A single 5 s window varies from run to run (docs/performance.md): the spread, not one
    ratio, shows where the ceiling is.
    """
    out: dict[str, list[float]] = {'full_speed_received_ratio': [],
                                   'full_speed_received_ratio_rules_free': []}
    for rows in windows:
        ratios = versus_echo(rows)
        for key, values in out.items():
            if key in ratios:
                values.append(ratios[key])
    return out


def _windows(at: list[float], latency: list[float], duration_s: float) -> list[float]:
    """p99 latency (ms) in each tenth of the run: a steady soak shows no trend."""
    if not at:
        return []
    t = np.asarray(at) - at[0]
    lat = np.asarray(latency)
    edges = np.linspace(0, max(t[-1], 1e-9), 11)
    out = []
    for lo, hi in zip(edges[:-1], edges[1:]):
        part = lat[(t >= lo) & (t <= hi)]
        out.append(float(np.percentile(part, 99) * 1e3) if len(part) else math.nan)
    return out


def _tool_dir() -> pathlib.Path:
    for prefix in os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep):
        path = pathlib.Path(prefix) / 'lib' / 'pr_singularity_monitor'
        if (path / 'monitor').is_file():
            return path
    raise RuntimeError('monitor entry point not found: source install/setup.bash')


def publish(rate: float, duration_s: float) -> int:
    """
    Run the live benchmark's publisher.

    It publishes a moving path (TT6, back and forth) as poses + joint states stamped now, at
    `rate` pairs per second (0 = as fast as it can). The path is sampled at the time elapsed,
    not one path sample per message: at any send rate the platform moves at the reference's own
    speed, as a robot would (a path stepped once per message moved 8 times too fast at 1 kHz and
    ~250 times at full speed, where the glitch rule rejected it and the monitor was timed on its
    fault path). Prints 'start' when the window opens and the number of pairs sent at the end.
    """
    import rclpy
    from geometry_msgs.msg import PoseStamped
    from sensor_msgs.msg import JointState

    from ..kinematics import quaternion_from_angles
    from ..nodes.qos import REPLAY_QOS

    rclpy.init()
    node = rclpy.create_node('bench_publisher')
    pose_pub = node.create_publisher(PoseStamped, POSE_TOPIC, REPLAY_QOS)
    joint_pub = node.create_publisher(JointState, JOINT_STATES_TOPIC, REPLAY_QOS)
    robot = Robot.default()
    table_hz = 2000.0                           # the path, tabulated finer than any send rate
    path = moving_path(None, table_hz)          # TT6 starts and ends at rest:
    path = np.concatenate([path, path[::-1]])   # back and forth has no jump
    quats = quaternion_from_angles(path[:, 2], path[:, 3]).tolist()
    qs = robot.inverse(path).tolist()
    xs = path.tolist()
    deadline = time.monotonic() + 10
    while (pose_pub.get_subscription_count() == 0 or joint_pub.get_subscription_count() == 0) \
            and time.monotonic() < deadline:
        time.sleep(0.01)
    time.sleep(0.5)
    js, msg = JointState(), PoseStamped()
    js.name = ['q13', 'q23', 'q33', 'q42']
    msg.header.frame_id = 'mocap'
    print('start', flush=True)
    sent = 0
    start = time.monotonic()
    period = 1.0 / rate if rate > 0 else 0.0
    while (elapsed := time.monotonic() - start) < duration_s:
        k = int(elapsed * table_hz) % len(xs)
        sec, nsec = divmod(time.time_ns(), 1_000_000_000)
        js.header.stamp.sec, js.header.stamp.nanosec = sec, nsec
        js.position = qs[k]
        joint_pub.publish(js)
        msg.header.stamp.sec, msg.header.stamp.nanosec = sec, nsec
        msg.pose.position.x, msg.pose.position.z = xs[k][0], xs[k][1]
        (msg.pose.orientation.x, msg.pose.orientation.y, msg.pose.orientation.z,
         msg.pose.orientation.w) = quats[k]
        pose_pub.publish(msg)
        sent += 1
        if period:
            delay = start + sent * period - time.monotonic()
            if delay > 0:
                time.sleep(delay)
    time.sleep(0.3)
    print(sent, flush=True)
    node.destroy_node()
    rclpy.try_shutdown()
    return 0


if __name__ == '__main__' and len(sys.argv) == 4 and sys.argv[1] == 'publish':
    sys.exit(publish(float(sys.argv[2]), float(sys.argv[3])))
