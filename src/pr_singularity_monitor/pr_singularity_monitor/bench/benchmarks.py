"""Benchmarks (`bench`): the project's figure next to a baseline measured in the same run.

Never run by the tests for timing; a smoke test only checks that `bench --quick` writes every
field. `python -m pr_singularity_monitor.benchmarks publish RATE DURATION` is the publisher
process of the live benchmark.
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

from .baseline import indices_from_ots, newton_ots, root_ots
from ..kinematics import Robot
from ..sim.trajectories import BY_NAME


def machine() -> dict[str, typing.Any]:
    model = "unknown"
    try:
        for line in pathlib.Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return {"cores": os.cpu_count(), "cpu": model, "python": platform.python_version(),
            "numpy": np.__version__, "platform": platform.platform()}


def _percentiles(samples: typing.Sequence[float]) -> dict[str, float]:
    arr = np.asarray(samples, dtype=float)
    return {"p50": float(np.percentile(arr, 50)), "p99": float(np.percentile(arr, 99)),
            "max": float(np.max(arr))}


def bench_single_pose(robot: Robot, quick: bool) -> dict[str, typing.Any]:
    """1. Indices of one pose: closed form vs the paper's nonlinear OTS system (Newton warm /
    scipy root cold), over the same poses (TT6 at 120 Hz)."""
    ref = BY_NAME["TT6"].poses()
    t = np.arange(len(ref)) * 0.1
    fine_t = np.arange(0, t[-1], 1 / 120)[: 300 if quick else 1800]
    poses = np.column_stack([np.interp(fine_t, t, ref[:, i]) for i in range(4)])
    ours, warm, cold, diff = [], [], [], 0.0
    prev = None
    for k, pose in enumerate(poses):
        args = tuple(float(v) for v in pose)
        t0 = time.perf_counter()
        one = robot.single.indices(*args)
        ours.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        ots = newton_ots(robot, pose, prev)
        det, omega = indices_from_ots(robot, pose, ots)
        warm.append(time.perf_counter() - t0)
        prev = ots
        if k % (10 if quick else 5) == 0:
            t0 = time.perf_counter()
            ots_cold = root_ots(robot, pose)
            indices_from_ots(robot, pose, ots_cold)
            cold.append(time.perf_counter() - t0)
        diff = max(diff, float(np.max(np.abs(np.array(one.omega_deg) - omega))),
                   abs(one.det_jd - det))
    o, w, c = _percentiles(ours), _percentiles(warm), _percentiles(cold)
    return {"poses": len(poses), "ours_us": {k: v * 1e6 for k, v in o.items()},
            "newton_warm_us": {k: v * 1e6 for k, v in w.items()},
            "scipy_root_cold_us": {k: v * 1e6 for k, v in c.items()},
            "ratio_vs_warm_p50": w["p50"] / o["p50"], "ratio_vs_cold_p50": c["p50"] / o["p50"],
            "max_abs_difference": diff,
            "targets": {"p50_us": 30.0, "ratio_vs_warm": 10.0, "difference": 1e-9}}


def bench_batch(robot: Robot, quick: bool) -> dict[str, typing.Any]:
    """2. Vectorised indices over N poses vs a Python loop of the single-pose call."""
    n = 100_000 if quick else 1_000_000
    rng = np.random.default_rng(0)
    poses = np.column_stack([rng.uniform(-0.2, 0.25, n), rng.uniform(0.6, 0.85, n),
                             rng.uniform(-0.5, 0.5, n), rng.uniform(-0.5, 0.7, n)])
    t0 = time.perf_counter()
    robot.indices(poses, screws=False)
    vec = time.perf_counter() - t0
    m = 5_000 if quick else 20_000
    t0 = time.perf_counter()
    for pose in poses[:m].tolist():
        robot.single.indices(*pose)
    loop = time.perf_counter() - t0
    return {"poses": n, "vectorised_poses_per_s": n / vec, "loop_poses_per_s": m / loop,
            "ratio": (n / vec) / (m / loop), "targets": {"poses_per_s": 1_000_000}}


def bench_forward(robot: Robot, quick: bool) -> dict[str, typing.Any]:
    """4. forward(q) per call vs a dense multistart Newton oracle."""
    rng = np.random.default_rng(1)
    count = 20 if quick else 100
    qs = robot.inverse(np.column_stack([rng.uniform(-0.2, 0.25, count), rng.uniform(0.6, 0.85, count),
                                        rng.uniform(-0.5, 0.5, count), rng.uniform(-0.5, 0.7, count)]))
    ours, oracle, found, oracle_found = [], [], 0, 0
    for q in qs:
        t0 = time.perf_counter()
        sol = robot.forward(q)
        ours.append(time.perf_counter() - t0)
        found += len(sol.poses)
        t0 = time.perf_counter()
        oracle_found += len(multistart_forward(robot, q, 300))
        oracle.append(time.perf_counter() - t0)
    o, r = _percentiles(ours), _percentiles(oracle)
    return {"calls": count, "ours_ms": {k: v * 1e3 for k, v in o.items()},
            "multistart_ms": {k: v * 1e3 for k, v in r.items()},
            "ratio_p50": r["p50"] / o["p50"], "solutions_ours": found,
            "solutions_multistart": oracle_found, "targets": {"median_ms": 5.0}}


def multistart_forward(robot: Robot, q: np.ndarray, starts: int, seed: int = 2) -> list[np.ndarray]:
    """Slow oracle: Newton from many random starts over the whole configuration space (the
    completeness test and the forward benchmark's baseline)."""
    rng = np.random.default_rng(seed)
    x = np.column_stack([rng.uniform(-0.7, 0.7, starts), rng.uniform(-1.3, 1.3, starts),
                         rng.uniform(-math.pi, math.pi, starts), rng.uniform(-math.pi, math.pi, starts)])
    with np.errstate(all="ignore"):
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
    every = sorted(p for p in bags.iterdir() if (p / "metadata.yaml").is_file())
    analyses = {p.name: analyze(load_recording(p), robot, Limits()) for p in every}
    tt = [trajectory_minima(a) for n, a in analyses.items() if n.startswith("TT")]
    cal = calibrate(tt)
    vt = [trajectory_minima(a) for n, a in analyses.items() if n.startswith("VT")]
    verify(vt, cal.det_jd_limit, cal.omega_limit_deg, cal.n_test)
    wall = time.perf_counter() - t0
    return {"bags": len(every), "wall_s": wall, "targets": {"wall_s": 10.0}}


def _cpu_seconds(pid: int) -> float:
    fields = pathlib.Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def _rss_mb(pid: int) -> float:
    for line in pathlib.Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) / 1024
    return math.nan


def bench_live(rates: typing.Sequence[float], duration_s: float) -> list[dict[str, typing.Any]]:
    """3. The monitor process fed by a publisher process over DDS on loopback; a probe here
    records every status: latency (pose stamp -> receipt), drops, the monitor's CPU and RSS."""
    import rclpy
    from rclpy.context import Context
    from rclpy.executors import SingleThreadedExecutor
    from std_msgs.msg import Bool

    from pr_msgs.msg import SingularityStatus

    from ..nodes.qos import STATUS_QOS, STOP_QOS
    from ..nodes.replay import ReplayNode  # noqa: F401  (import check: nodes installed)

    lib = _tool_dir()
    results = []
    for rate in rates:
        state_dir = tempfile.TemporaryDirectory(prefix="pr-monitor-bench-")
        monitor = subprocess.Popen([str(lib / "monitor"), "--ros-args",
                                    "-p", f"state_file:={state_dir.name}/state.json",
                                    "-p", "pose_timeout_s:=1.0",
                                    "-p", "joint_state_timeout_s:=1.0", "-p",
                                    "sensor_qos_depth:=100", "-p", "max_stamp_skew_s:=1.0",
                                    "--log-level", "error"],
                                   stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        context = Context()
        rclpy.init(context=context)
        probe = rclpy.create_node("bench_probe", context=context)
        got: list[float] = []
        got_at: list[float] = []
        stops: list[bool] = []

        def on_status(m: typing.Any) -> None:
            now = time.time()
            got.append(now - (m.header.stamp.sec + m.header.stamp.nanosec * 1e-9))
            got_at.append(now)

        probe.create_subscription(SingularityStatus, "/singularity/status", on_status, STATUS_QOS)
        probe.create_subscription(Bool, "/singularity/stop", lambda m: stops.append(m.data), STOP_QOS)
        executor = SingleThreadedExecutor(context=context)
        executor.add_node(probe)
        deadline = time.monotonic() + 20
        while not stops and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.05)
        cpu0 = _cpu_seconds(monitor.pid)
        publisher = subprocess.Popen([sys.executable, "-m", "pr_singularity_monitor.bench.benchmarks",
                                      "publish", str(rate), str(duration_s)],
                                     stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
        t_start = time.monotonic()
        rss_samples = []
        next_rss = t_start
        while publisher.poll() is None and time.monotonic() - t_start < duration_s + 30:
            executor.spin_once(timeout_sec=0.01)
            if time.monotonic() >= next_rss:
                rss_samples.append((round(time.monotonic() - t_start, 1), _rss_mb(monitor.pid)))
                next_rss += max(duration_s / 20, 1.0)
        drain = time.monotonic() + 1.0
        while time.monotonic() < drain:
            executor.spin_once(timeout_sec=0.01)
        lines = [ln.strip() for ln in (publisher.stdout.read() or "").splitlines()]
        sent = next((int(ln) for ln in reversed(lines) if ln.isdigit()), 0)
        cpu = _cpu_seconds(monitor.pid) - cpu0
        rss = _rss_mb(monitor.pid)
        monitor.terminate()
        try:
            monitor.wait(timeout=5)
        except subprocess.TimeoutExpired:
            monitor.kill()
            monitor.wait(timeout=5)
        executor.shutdown()
        probe.destroy_node()
        context.try_shutdown()
        state_dir.cleanup()
        lat = _percentiles(got) if got else {"p50": math.nan, "p99": math.nan, "max": math.nan}
        elapsed = max(duration_s, 1e-9)
        results.append({"rate_hz": rate, "sent": sent, "received": len(got),
                        "dropped": sent - len(got), "achieved_hz": sent / elapsed,
                        "latency_ms": {k: v * 1e3 for k, v in lat.items()},
                        "monitor_cpu_percent": 100.0 * cpu / elapsed, "monitor_rss_mb": rss,
                        "rss_mb_over_time": rss_samples,
                        "latency_p99_ms_by_window": _windows(got_at, got, duration_s)})
    return results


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
    for prefix in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep):
        path = pathlib.Path(prefix) / "lib" / "pr_singularity_monitor"
        if (path / "monitor").is_file():
            return path
    raise RuntimeError("monitor entry point not found: source install/setup.bash")


def publish(rate: float, duration_s: float) -> int:
    """The live benchmark's publisher: poses + joint states at `rate` (0 = as fast as it can)."""
    import rclpy
    from geometry_msgs.msg import PoseStamped
    from sensor_msgs.msg import JointState

    from ..nodes.qos import REPLAY_QOS

    rclpy.init()
    node = rclpy.create_node("bench_publisher")
    pose_pub = node.create_publisher(PoseStamped, "/mocap/platform/pose", REPLAY_QOS)
    joint_pub = node.create_publisher(JointState, "/joint_states", REPLAY_QOS)
    robot = Robot.default()
    pose = np.array([0.1, 0.7, 0.0, 0.0])
    q = [float(v) for v in robot.inverse(pose)[0]]
    deadline = time.monotonic() + 10
    while (pose_pub.get_subscription_count() == 0 or joint_pub.get_subscription_count() == 0) \
            and time.monotonic() < deadline:
        time.sleep(0.01)
    time.sleep(0.5)
    sent = 0
    start = time.monotonic()
    period = 1.0 / rate if rate > 0 else 0.0
    while time.monotonic() - start < duration_s:
        now = time.time()
        sec, nsec = int(now), int((now % 1) * 1e9)
        js = JointState()
        js.header.stamp.sec, js.header.stamp.nanosec = sec, nsec
        js.name = ["q13", "q23", "q33", "q42"]
        js.position = q
        joint_pub.publish(js)
        msg = PoseStamped()
        msg.header.stamp.sec, msg.header.stamp.nanosec = sec, nsec
        msg.pose.position.x, msg.pose.position.z = 0.1, 0.7
        msg.pose.orientation.w = 1.0
        pose_pub.publish(msg)
        sent += 1
        if period:
            next_due = start + sent * period
            delay = next_due - time.monotonic()
            if delay > 0:
                time.sleep(delay)
    time.sleep(0.3)
    print(sent)
    node.destroy_node()
    rclpy.try_shutdown()
    return 0


if __name__ == "__main__" and len(sys.argv) == 4 and sys.argv[1] == "publish":
    sys.exit(publish(float(sys.argv[2]), float(sys.argv[3])))
