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
Fail-safety at the edges, against the monitor executable over DDS (issue 18).

Each test starts the installed monitor as its own process and drives it from a probe node: input
values over the whole float64 range and a negative /clock never kill it (a latched stop, and it
keeps republishing and answering resets); SIGTERM and SIGINT leave a stop True as its last word;
a deadline-aware subscriber is told of a SIGKILL; namespaced monitors keep a state file each; a
full or read-only state directory is an ERROR that refuses resets; cross-checked parameters are
start-up errors; a latched NO_DATA state file is restored as latched, a start-up one is not.
"""

from __future__ import annotations

import contextlib
import errno
import json
import os
import pathlib
import signal
import subprocess
import time
import typing

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import PoseStamped
import numpy as np
from pr_singularity_monitor.bench.benchmarks import stop_process
from pr_singularity_monitor.kinematics import Robot
from pr_singularity_monitor.monitoring.core import identity_of
from pr_singularity_monitor.monitoring.decision import Limits, Reason
from pr_singularity_monitor.nodes.qos import DIAGNOSTICS_QOS, sensor_qos, STATUS_QOS, STOP_QOS
from pr_singularity_monitor_msgs.msg import SingularityStatus
import pytest
from rclpy.event_handler import SubscriptionEventCallbacks
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from rosutil import drain, Probe, spin_for, spin_until, WAIT_S
from sensor_msgs.msg import JointState
from std_msgs.msg import Bool
from std_srvs.srv import Trigger
from test_cli_indices import installed_tool
from test_nodes_processes import PATIENT_ARGS, SAFE, stream, stream_clean_window, UNSAFE

WINDOW_S = 0.6
"""reset_window_s of these tests (the product requires at least twice watchdog_period_s and three
clean samples per stream); a reset is called only after stream_clean_window has held the input
clean for longer, by the monitor's own steady clock."""
ARGS = [*PATIENT_ARGS, '-p', f'reset_window_s:={WINDOW_S}']
"""No stall of this machine can latch a stale stop in these monitors (rosutil.PATIENT): these
tests are about values, latching, signals, names and state files, not about the timeouts."""
DIAG_ARGS = ['-p', 'diagnostics_period_s:=0.2']
REMAPPED = ('/singularity/stop', '/singularity/status', '/singularity/speed_scale',
            '/singularity/reset', '/singularity/accept_assembly_mode', '/joint_states',
            '/mocap/platform/pose')
"""Names a namespaced monitor is remapped under its namespace explicitly (valid whether the
product's names are absolute or relative)."""
HUGE = [1e308, 0.75, 0.75, 0.72]


class EdgeProbe(Probe):
    """
    The shared Probe's topics under a namespace, plus /diagnostics, /clock and the reset service.

    Probe itself is bound to the absolute names.
    """

    def __init__(self, context: typing.Any, ns: str = '') -> None:
        Node.__init__(self, f'edge_probe{ns.replace("/", "_")}', context=context)
        self.status: list[SingularityStatus] = []
        self.stops: list[bool] = []
        self.sent_stamps: list[int] = []
        self.diagnostics: list[DiagnosticStatus] = []
        self.pose_pub = self.create_publisher(PoseStamped, f'{ns}/mocap/platform/pose',
                                              sensor_qos(50))
        self.joint_pub = self.create_publisher(JointState, f'{ns}/joint_states', sensor_qos(50))
        self.create_subscription(SingularityStatus, f'{ns}/singularity/status',
                                 self.status.append, STATUS_QOS)
        self.create_subscription(Bool, f'{ns}/singularity/stop',
                                 lambda m: self.stops.append(m.data), STOP_QOS)
        self.create_subscription(DiagnosticArray, '/diagnostics', self._on_diagnostics,
                                 DIAGNOSTICS_QOS)
        self.clock_pub = self.create_publisher(
            Clock, '/clock', QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE))
        self.reset_client = self.create_client(Trigger, f'{ns}/singularity/reset')

    def _on_diagnostics(self, msg: DiagnosticArray) -> None:
        self.diagnostics.extend(s for s in msg.status if 'singularity_monitor' in s.name)

    def send_clock(self, t_s: float) -> None:
        msg = Clock()
        msg.clock.sec, msg.clock.nanosec = divmod(int(round(t_s * 1e9)), 1_000_000_000)
        self.clock_pub.publish(msg)


@pytest.fixture()
def graph(ros_context):
    """
    Yield a SingleThreadedExecutor, a factory of probes and one of monitor processes.

    Probes: one per namespace. Every process still running at the end is stopped.
    """
    executor = SingleThreadedExecutor(context=ros_context)
    probes: list[EdgeProbe] = []
    procs: list[subprocess.Popen] = []

    def probe(ns: str = '') -> EdgeProbe:
        p = EdgeProbe(ros_context, ns)
        executor.add_node(p)
        probes.append(p)
        return p

    def monitor(log: pathlib.Path, *args: str, env: dict[str, str] | None = None
                ) -> subprocess.Popen:
        with log.open('a') as out:
            proc = subprocess.Popen([str(installed_tool('monitor')), '--ros-args', *args],
                                    stdout=out, stderr=subprocess.STDOUT, env=env)
        procs.append(proc)
        return proc

    yield executor, probe, monitor
    for proc in procs:
        stop_process(proc)
    executor.shutdown()
    for p in probes:
        p.destroy_node()


def ns_args(ns: str) -> list[str]:
    """Return a monitor's arguments under namespace ns: the namespace, each name remapped."""
    args = ['-r', f'__ns:={ns}']
    for name in REMAPPED:
        args += ['-r', f'{name}:={ns}{name}']
    return args


def wait_started(executor, probe: EdgeProbe, proc: subprocess.Popen) -> None:
    assert spin_until(executor, lambda: (probe.joint_pub.get_subscription_count() > 0
                                         and bool(probe.stops)) or proc.poll() is not None,
                      WAIT_S)
    assert proc.poll() is None, f'monitor exited with {proc.returncode}'
    assert probe.reset_client.wait_for_service(timeout_sec=WAIT_S)


def reset(executor, probe: EdgeProbe) -> Trigger.Response:
    future = probe.reset_client.call_async(Trigger.Request())
    executor.spin_until_future_complete(future, timeout_sec=WAIT_S)
    assert future.done(), 'the reset service did not answer'
    return future.result()


def reset_after_clean(executor, probe: EdgeProbe, robot: Robot,
                      x: np.ndarray = SAFE) -> Trigger.Response:
    """Stream x until the monitor held it clean for longer than the reset window; reset once."""
    stream_clean_window(executor, probe, robot, WINDOW_S, x)
    return reset(executor, probe)


def clear(executor, probe: EdgeProbe, robot: Robot) -> None:
    """Stream SAFE until the start-up stop clears by itself; assert that it did (no reset)."""
    stream(executor, probe, robot, SAFE, WAIT_S, until=lambda: probe.last_stop() is False)
    assert probe.last_stop() is False, probe.status[-1].reason_text if probe.status else ''


def send_garbage(executor, probe: EdgeProbe, robot: Robot, q: typing.Sequence[float] | None,
                 pose: dict[str, typing.Any] | None, n: int = 3) -> None:
    """
    Send n pairs, 10 ms apart, of garbage joints q or of a garbage pose.

    Garbage joints q go with SAFE's pose, or SAFE's joints with a garbage pose (keyword
    arguments of Probe.send_pose: x, y, quat).
    """
    good_q = robot.inverse(SAFE)[0]
    for _ in range(n):
        stamp = time.time_ns()
        probe.send_joints(good_q if q is None else q, stamp)
        if pose is None:
            probe.send_pose(SAFE, stamp)
        else:
            probe.send_pose(pose.get('x', SAFE), stamp, y=pose.get('y', 0.0),
                            quat=pose.get('quat'))
        spin_for(executor, 0.01)


REPUBLISHED_HZ = 2.0
"""A live node still republishes its stop (20 Hz; the rate itself is held by
test_nodes_processes.test_stop_is_republished_at_its_rate): at least this, however starved."""


def stop_rate(executor, probe: EdgeProbe, seconds: float = 1.0) -> float:
    n, start = len(probe.stops), time.monotonic()
    spin_for(executor, seconds)
    return (len(probe.stops) - n) / (time.monotonic() - start)


def output(proc: subprocess.Popen, log: pathlib.Path) -> str:
    stop_process(proc)
    return log.read_text(errors='replace')


def start(graph, tmp_path: pathlib.Path) -> tuple:
    """Start a monitor on a fresh state file with a probe: (executor, probe, proc, log)."""
    executor, make_probe, monitor = graph
    probe = make_probe()
    log = tmp_path / 'monitor.log'
    proc = monitor(log, *ARGS, '-p', f'state_file:={tmp_path / "s.json"}')
    wait_started(executor, probe, proc)
    return executor, probe, proc, log


# --- 1. never crash on input -------------------------------------------------------------

def test_huge_joint_value_latches_bad_input_and_the_node_lives(graph, robot, tmp_path) -> None:
    executor, probe, proc, log = start(graph, tmp_path)
    clear(executor, probe, robot)
    probe.status.clear()

    first = len(probe.stops)
    send_garbage(executor, probe, robot, HUGE, None)
    assert spin_until(executor, lambda: probe.last_stop() is True or proc.poll() is not None,
                      WAIT_S)
    assert proc.poll() is None, f'monitor died ({proc.returncode}):\n{output(proc, log)}'
    assert probe.last_stop() is True
    stream(executor, probe, robot, SAFE, 1.0)           # clean input does not clear the latch
    assert proc.poll() is None
    after = probe.stops[first:]
    assert True in after and all(after[after.index(True):]), after
    assert probe.status and probe.status[-1].stop
    assert probe.status[-1].latched_reason & Reason.BAD_INPUT, probe.status[-1].reason_text

    rate = stop_rate(executor, probe)                   # still republishing (at 20 Hz idle)
    assert rate >= REPUBLISHED_HZ, rate
    after = probe.stops[first:]                         # (False republished until it rose)
    assert all(after[after.index(True):])

    for _ in range(int((WINDOW_S + 0.3) / 0.03)):       # huge values for longer than a window
        send_garbage(executor, probe, robot, HUGE, None, n=3)
    response = reset(executor, probe)
    assert not response.success, response.message
    assert probe.last_stop() is True and proc.poll() is None

    response = reset_after_clean(executor, probe, robot)    # clean again: the latch clears
    assert response.success, response.message
    assert spin_until(executor, lambda: probe.last_stop() is False, WAIT_S)


GARBAGE = [
    ('joints at float max', [1.7976931348623157e308] * 4, None),
    ('subnormal joint', [0.75, 5e-324, 0.75, 0.72], None),
    ('huge quaternion', None, {'quat': (1e308, 0.0, 0.0, 1e308)}),
]
"""Each sent with the stop False: it must rise."""
MORE_GARBAGE = [
    ('joint -1e308', [-1e308, 0.75, 0.75, 0.72], None),
    ('smallest normal joint', [0.75, 0.75, 2.2250738585072014e-308, 0.72], None),
    ('-0.0 joint', [0.75, 0.75, 0.75, -0.0], None),
    ('pose x 1e308', None, {'x': np.array([1e308, 0.7, 0.0, 0.0])}),
    ('pose y -1e308', None, {'y': -1e308}),
    ('subnormal quaternion', None, {'quat': (5e-324, 0.0, 0.0, 5e-324)}),
    ('-0.0 quaternion', None, {'quat': (-0.0, -0.0, -0.0, -0.0)}),
]
"""Sent while stopped (a reset before each costs a reset window): the node must live."""


def test_extreme_values_stop_and_never_kill_the_node(graph, robot, tmp_path) -> None:
    executor, probe, proc, log = start(graph, tmp_path)
    clear(executor, probe, robot)
    for name, q, pose in GARBAGE:
        if probe.last_stop() is not False:
            response = reset_after_clean(executor, probe, robot)
            assert response.success, f'{name}: {response.message}'
            assert spin_until(executor, lambda: probe.last_stop() is False, WAIT_S), name
        send_garbage(executor, probe, robot, q, pose)
        assert spin_until(executor,
                          lambda: probe.last_stop() is True or proc.poll() is not None, WAIT_S)
        assert proc.poll() is None, f'{name} killed it:\n{output(proc, log)}'
        assert probe.last_stop() is True, name
        stream(executor, probe, robot, SAFE, 0.2)
        assert probe.last_stop() is True, f'{name}: not latched'
    for name, q, pose in MORE_GARBAGE:
        send_garbage(executor, probe, robot, q, pose)
        stream(executor, probe, robot, SAFE, 0.05)
        assert proc.poll() is None, f'{name} killed it:\n{output(proc, log)}'
    first = len(probe.stops)
    assert stop_rate(executor, probe) >= REPUBLISHED_HZ
    assert all(probe.stops[first:])
    assert proc.poll() is None


class SimClock:
    """A /clock the test advances by hand, with input stamped on it."""

    def __init__(self, executor, probe: EdgeProbe, robot: Robot, start_s: float = 1000.0
                 ) -> None:
        self.executor, self.probe, self.robot, self.t = executor, probe, robot, start_s

    def stream(self, x: np.ndarray, seconds: float, *, tick: bool = True,
               until: typing.Callable[[], bool] | None = None) -> None:
        """
        Send pairs of x every 10 ms stamped on the sim clock.

        With tick, the clock advances by 10 ms per pair and is published; without, it stands
        still and is not published.
        """
        q = self.robot.inverse(x)[0]
        end = time.monotonic() + seconds
        while time.monotonic() < end and not (until is not None and until()):
            if tick:
                self.t += 0.01
                self.probe.send_clock(self.t)
            stamp = int(round(self.t * 1e9))
            self.probe.send_joints(q, stamp)
            self.probe.send_pose(x, stamp)
            spin_for(self.executor, 0.01)

    def pause(self, seconds: float) -> None:
        """
        Publish nothing for `seconds`; the sim clock then resumes where wall time is.

        The monitor takes what is in flight.
        """
        spin_for(self.executor, seconds)
        self.t += seconds


def test_negative_clock_is_a_latched_stop_not_a_crash(graph, robot, tmp_path) -> None:
    executor, make_probe, monitor = graph
    probe = make_probe()
    log = tmp_path / 'monitor.log'
    proc = monitor(log, *ARGS, '-p', 'use_sim_time:=true',
                   '-p', f'state_file:={tmp_path / "s.json"}')
    wait_started(executor, probe, proc)
    sim = SimClock(executor, probe, robot)

    # Control: the same sequence with no negative /clock keeps the stop False (ARGS: no stall
    # can latch a stale stop, so one pass, no second try).
    sim.stream(SAFE, WAIT_S, until=lambda: probe.last_stop() is False)
    assert probe.last_stop() is False, probe.status[-1].reason_text if probe.status else ''
    sim.pause(0.05)
    sim.stream(SAFE, 0.5)
    assert probe.last_stop() is False, probe.status[-1].reason_text if probe.status else ''

    probe.stops.clear()
    msg = Clock()
    msg.clock.sec = -1
    probe.clock_pub.publish(msg)
    sim.pause(0.05)                     # (the clock subscription keeps only the newest one)
    assert proc.poll() is None, f'negative /clock killed it:\n{output(proc, log)}'
    sim.stream(SAFE, 1.0)                                # the clock runs on, input is clean
    assert proc.poll() is None, f'monitor died ({proc.returncode}):\n{output(proc, log)}'
    assert True in probe.stops, probe.stops
    assert probe.last_stop() is True, 'the stop cleared without a reset'
    assert all(probe.stops[probe.stops.index(True):])
    assert probe.status and probe.status[-1].stop
    print(f'after a negative /clock: {probe.status[-1].reason_text}')


# --- 2. last words -----------------------------------------------------------------------

@pytest.mark.parametrize('sig', [signal.SIGTERM, signal.SIGINT], ids=['SIGTERM', 'SIGINT'])
def test_a_signal_leaves_stop_true_as_the_last_word(graph, robot, tmp_path, sig) -> None:
    executor, probe, proc, log = start(graph, tmp_path)
    clear(executor, probe, robot)
    stream(executor, probe, robot, SAFE, 0.2)
    assert probe.last_stop() is False
    n = len(probe.stops)
    proc.send_signal(sig)
    q, end = robot.inverse(SAFE)[0], time.monotonic() + WAIT_S   # bounds the exit
    while proc.poll() is None and time.monotonic() < end:    # clean input to the very end
        stamp = time.time_ns()
        probe.send_joints(q, stamp)
        probe.send_pose(SAFE, stamp)
        spin_for(executor, 0.01)
    assert proc.poll() == 0, f'exit {proc.returncode}:\n{output(proc, log)}'
    # anything still in flight: taken until nothing more comes (not a fixed 0.5 s)
    assert drain(executor, lambda: (len(probe.stops), len(probe.status)))
    assert probe.stops[n:], 'nothing published after the signal'
    assert probe.stops[-1] is True, f'last word False after {sig!r}: {probe.stops[n:]}'


TOLD_S = 5.0
"""Bound of a deadline-missed event's arrival after a SIGKILL, beside a saturated CPU."""


def test_sigkill_is_told_to_a_deadline_aware_subscriber(graph, tmp_path) -> None:
    executor, make_probe, monitor = graph
    probe = make_probe()
    got: list[bool] = []
    missed: list[float] = []
    probe.create_subscription(
        Bool, '/singularity/stop', lambda m: got.append(m.data), STOP_QOS,
        event_callbacks=SubscriptionEventCallbacks(
            deadline=lambda _e: missed.append(time.monotonic())))
    proc = monitor(tmp_path / 'monitor.log', *ARGS, '-p', f'state_file:={tmp_path / "s.json"}')
    wait_started(executor, probe, proc)
    assert spin_until(executor, lambda: bool(got), WAIT_S)
    spin_for(executor, 0.5)
    alive_misses = len(missed)
    killed = time.monotonic()
    proc.send_signal(signal.SIGKILL)
    assert spin_until(executor, lambda: any(t > killed for t in missed), WAIT_S), \
        'no deadline-missed event after SIGKILL'
    latency = min(t for t in missed if t > killed) - killed
    print(f'deadline-missed event {latency * 1e3:.0f} ms after SIGKILL '
          f'(deadline {STOP_QOS.deadline.nanoseconds * 1e-9:.3f} s; {alive_misses} misses '
          'while alive)')
    # the deadline is 0.1 s; the rest is how late this process is scheduled to hear of it:
    # told within TOLD_S however busy the machine (idle: ~0.1-0.2 s)
    assert latency <= TOLD_S, latency
    assert proc.wait(timeout=WAIT_S) == -signal.SIGKILL


# --- 3. a state file per node ------------------------------------------------------------

def test_namespaced_monitors_keep_a_state_file_each(graph, robot, tmp_path) -> None:
    executor, make_probe, monitor = graph
    home = tmp_path / 'shared_ros_home'
    env = {**os.environ, 'ROS_HOME': str(home)}
    names = ('/robot1', '/robot2')
    files = {ns: home / 'pr_singularity_monitor' / ns[1:] / 'singularity_monitor.json'
             for ns in names}
    probes = {ns: make_probe(ns) for ns in names}
    procs = {ns: monitor(tmp_path / f'{ns[1:]}.log', *ARGS, *ns_args(ns), env=env)
             for ns in names}
    for ns in names:
        wait_started(executor, probes[ns], procs[ns])
    for ns in names:                        # both latch a stop at a singular pose
        clear(executor, probes[ns], robot)
        stream(executor, probes[ns], robot, UNSAFE, WAIT_S,
               until=lambda p=probes[ns]: p.last_stop() is True)
        assert probes[ns].last_stop() is True, ns
    for ns in names:
        assert json.loads(files[ns].read_text())['stopped'] is True, ns

    p1, p2 = probes['/robot1'], probes['/robot2']
    response = reset_after_clean(executor, p2, robot)
    assert response.success, response.message
    assert spin_until(executor, lambda: p2.last_stop() is False, WAIT_S)
    assert json.loads(files['/robot2'].read_text())['stopped'] is False
    saved = json.loads(files['/robot1'].read_text())
    assert saved['stopped'] is True and saved['latched_reason'] & Reason.DET_BELOW_LIMIT, saved
    assert not (home / 'pr_singularity_monitor' / 'singularity_monitor.json').exists()

    procs['/robot1'].send_signal(signal.SIGKILL)
    assert procs['/robot1'].wait(timeout=WAIT_S) == -signal.SIGKILL
    spin_for(executor, 0.1)
    p1.stops.clear()
    p1.status.clear()
    again = monitor(tmp_path / 'robot1.log', *ARGS, *ns_args('/robot1'), env=env)
    assert spin_until(executor, lambda: bool(p1.stops) or again.poll() is not None, WAIT_S)
    assert again.poll() is None
    assert p1.stops[0] is True, 'the respawned robot1 started with its stop False'
    stream(executor, p1, robot, SAFE, WAIT_S, until=lambda: bool(p1.status))
    stream(executor, p1, robot, SAFE, 1.0)              # clean input does not clear it
    assert p1.status and all(s.stop for s in p1.status)
    assert all(p1.stops)
    assert p1.status[-1].latched_reason & Reason.DET_BELOW_LIMIT, p1.status[-1].reason_text
    response = reset_after_clean(executor, p1, robot)
    assert response.success, response.message
    assert spin_until(executor, lambda: p1.last_stop() is False, WAIT_S)


# --- 4. state file write failures --------------------------------------------------------

@contextlib.contextmanager
def small_tmpfs(mount_point: pathlib.Path, case: str) -> typing.Iterator[None]:
    """
    Mount a 64 KiB tmpfs at mount_point, filled to ENOSPC or remounted read-only.

    It is unmounted at the end whatever happens.
    """
    mount_point.mkdir()
    subprocess.run(['mount', '-t', 'tmpfs', '-o', 'size=64k', 'tmpfs', str(mount_point)],
                   check=True)
    try:
        if case == 'full':
            fd = os.open(mount_point / 'filler', os.O_WRONLY | os.O_CREAT, 0o644)
            try:
                with pytest.raises(OSError) as err:
                    while True:
                        os.write(fd, b'\0' * 4096)
                assert err.value.errno == errno.ENOSPC
            finally:
                os.close(fd)
            with pytest.raises(OSError):                 # not even a small file fits
                with (mount_point / 'probe.json').open('w') as f:
                    f.write('x' * 200)
            (mount_point / 'probe.json').unlink(missing_ok=True)
        else:
            subprocess.run(['mount', '-o', 'remount,ro', str(mount_point)], check=True)
        yield
    finally:
        if subprocess.run(['umount', str(mount_point)], check=False).returncode != 0:
            subprocess.run(['umount', '-l', str(mount_point)], check=False)


def names_state_file(message: str, state: pathlib.Path) -> bool:
    return state.name in message or 'state file' in message.lower()


@pytest.mark.parametrize('case', ['full', 'read-only'])
def test_unwritable_state_file_is_an_error_and_refuses_resets(
        graph, robot, tmp_path, case) -> None:
    if os.geteuid() != 0:
        pytest.skip('mounting a tmpfs needs root')
    executor, make_probe, monitor = graph
    probe = make_probe()
    state_dir = tmp_path / 'state'
    state = state_dir / 'monitor.json'
    log = tmp_path / 'monitor.log'
    with small_tmpfs(state_dir, case):
        proc = monitor(log, *ARGS, *DIAG_ARGS, '-p', f'state_file:={state}')
        wait_started(executor, probe, proc)
        # Clean, safe input: the start-up stop's end (or the learnt assembly mode) must be
        # written, and cannot be: streamed until /diagnostics says so (not for a fixed 1 s)
        n = len(probe.diagnostics)
        stream(executor, probe, robot, SAFE, WAIT_S,
               until=lambda: len(probe.diagnostics) > n
               and probe.diagnostics[-1].level == DiagnosticStatus.ERROR)
        assert len(probe.diagnostics) > n, 'no /diagnostics'
        diag = probe.diagnostics[-1]
        assert diag.level == DiagnosticStatus.ERROR, (diag.level, diag.message,
                                                      probe.last_stop())

        stream(executor, probe, robot, UNSAFE, WAIT_S, until=lambda: probe.last_stop() is True)
        assert probe.last_stop() is True
        for _ in range(2):                   # refused, even after a long clean stretch
            response = reset_after_clean(executor, probe, robot)
            assert not response.success, response.message
            assert names_state_file(response.message, state), response.message
        assert probe.last_stop() is True
        n = len(probe.diagnostics)
        stream(executor, probe, robot, SAFE, WAIT_S, until=lambda: len(probe.diagnostics) > n)
        assert probe.diagnostics[-1].level == DiagnosticStatus.ERROR
        assert proc.poll() is None
        text = output(proc, log)
    errors = [line for line in text.splitlines()
              if 'ERROR' in line and names_state_file(line, state)]
    assert errors, text
    print(f'{case}: diagnostics {diag.message!r}; reset: {response.message!r}; log: {errors[0]}')


# --- 5. cross-checked parameters ---------------------------------------------------------

TIMEOUTS_025 = ('pose_timeout_s:=0.25', 'joint_state_timeout_s:=0.25')
BAD_PARAMETERS = [
    (('watchdog_period_s:=0.2', *TIMEOUTS_025, 'reset_window_s:=1.0'),
     ('watchdog_period_s', ('pose_timeout_s', 'joint_state_timeout_s'))),
    (('reset_window_s:=0.015', 'watchdog_period_s:=0.01'),
     ('reset_window_s', ('watchdog_period_s',))),
    (('reset_window_s:=0.0',), ('reset_window_s',)),
    (('max_sample_age_s:=3600.0',), ('max_sample_age_s',)),
    (('max_future_s:=3600.0',), ('max_future_s',)),
    (('max_stamp_skew_s:=1.0',), ('max_stamp_skew_s',)),
    (('branch_tolerance_m:=0.1',), ('branch_tolerance_m',)),
    (('branch_tolerance_deg:=90.0',), ('branch_tolerance_deg',)),
]
GOOD_PARAMETERS = ('watchdog_period_s:=0.1', *TIMEOUTS_025, 'reset_window_s:=0.55',
                   'max_sample_age_s:=0.9', 'max_future_s:=0.9', 'max_stamp_skew_s:=0.4',
                   'branch_tolerance_m:=0.04', 'branch_tolerance_deg:=14.0')
"""Inside every bound above: must start (the errors above are not a monitor that refuses
everything)."""


def p_args(params: typing.Sequence[str]) -> list[str]:
    return [arg for p in params for arg in ('-p', p)]


def test_cross_checked_parameters_are_start_up_errors(graph, tmp_path) -> None:
    executor, make_probe, monitor = graph
    probe = make_probe()
    good = monitor(tmp_path / 'good.log', *p_args(GOOD_PARAMETERS),
                   '-p', f'state_file:={tmp_path / "good.json"}')
    assert spin_until(executor, lambda: bool(probe.stops) or good.poll() is not None, WAIT_S)
    assert good.poll() is None, output(good, tmp_path / 'good.log')
    stop_process(good)
    assert spin_until(executor, lambda: probe.count_publishers('/singularity/stop') == 0,
                      WAIT_S)                        # gone from the graph
    assert drain(executor, lambda: (len(probe.stops), len(probe.status)))
    probe.stops.clear()
    probe.status.clear()

    procs = [monitor(tmp_path / f'bad{i}.log', *p_args(params),
                     '-p', f'state_file:={tmp_path / f"bad{i}.json"}')
             for i, (params, _) in enumerate(BAD_PARAMETERS)]
    # Each must exit; one that publishes has started: let the others refuse, then name it.
    # (eight processes start at once: twice the bound of one start)
    spin_until(executor, lambda: (all(p.poll() is not None for p in procs)
                                  or bool(probe.stops) or bool(probe.status)), 2 * WAIT_S)
    spin_until(executor, lambda: all(p.poll() is not None for p in procs), WAIT_S)
    spin_for(executor, 0.5)
    problems = []
    for i, (proc, (params, names)) in enumerate(zip(procs, BAD_PARAMETERS)):
        running = proc.poll() is None
        text = output(proc, tmp_path / f'bad{i}.log')
        if running:
            problems.append(f'{params}: started (accepted)')
            continue
        if proc.returncode != 1:
            problems.append(f'{params}: exit {proc.returncode}')
        for name in names:
            alternatives = (name,) if isinstance(name, str) else name
            if not any(a in text for a in alternatives):
                problems.append(f'{params}: {" or ".join(alternatives)} not named in {text!r}')
    assert not problems, '\n'.join(problems)
    assert probe.stops == [] and probe.status == []


# --- 6. latched NO_DATA versus the start-up stop in the state file -----------------------

def no_data_state(armed: bool) -> str:
    """Return a state file of the default build and limits (their digest) with a NO_DATA stop."""
    return json.dumps({'format': 'pr_singularity_monitor/latch-state', 'version': 3,
                       'stopped': True, 'latched_reason': int(Reason.NO_DATA), 'armed': armed,
                       'assembly_mode_sign': 0, 'branch_pose': None,
                       'identity_digest': identity_of(Robot.default(), Limits())})


def test_a_latched_no_data_state_file_is_held_until_a_reset(graph, robot, tmp_path) -> None:
    executor, make_probe, monitor = graph
    probe = make_probe()
    state = tmp_path / 's.json'
    state.write_text(no_data_state(armed=True))
    proc = monitor(tmp_path / 'monitor.log', *ARGS, '-p', f'state_file:={state}')
    wait_started(executor, probe, proc)
    assert probe.stops[0] is True
    stream(executor, probe, robot, SAFE, WAIT_S, until=lambda: bool(probe.status))
    stream(executor, probe, robot, SAFE, 1.0)           # clean input does not clear it
    assert all(probe.stops), probe.stops
    assert probe.status and all(s.stop for s in probe.status)
    assert probe.status[-1].reason & Reason.LATCHED, probe.status[-1].reason_text
    assert probe.status[-1].latched_reason & Reason.NO_DATA, probe.status[-1].reason_text
    response = reset_after_clean(executor, probe, robot)
    assert response.success, response.message
    assert spin_until(executor, lambda: probe.last_stop() is False, WAIT_S)


def test_a_start_up_stop_state_file_is_a_clean_start(graph, robot, tmp_path) -> None:
    executor, make_probe, monitor = graph
    probe = make_probe()
    state = tmp_path / 's.json'
    state.write_text(no_data_state(armed=False))
    # ARGS: a stall of this machine must not latch a stale stop here, where the stop has to
    # clear with no reset.
    proc = monitor(tmp_path / 'monitor.log', *ARGS, '-p', f'state_file:={state}')
    wait_started(executor, probe, proc)
    assert probe.stops[0] is True                        # the start-up stop
    stream(executor, probe, robot, SAFE, WAIT_S, until=lambda: probe.last_stop() is False)
    assert probe.last_stop() is False, probe.status[-1].reason_text if probe.status else ''
    assert json.loads(state.read_text())['stopped'] is False
