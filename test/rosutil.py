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

"""Test helpers for real rclpy executors: bounded spins and a probe node."""

from __future__ import annotations

import time
import typing

from geometry_msgs.msg import PoseStamped
import numpy as np
from pr_msgs.msg import PRArrayH
from pr_singularity_monitor.kinematics import quaternion_from_angles
from pr_singularity_monitor.nodes.qos import sensor_qos, STATUS_QOS, STOP_QOS
from pr_singularity_monitor_msgs.msg import SingularityStatus
from rclpy.logging import LoggingSeverity
from rclpy.node import Node
from rclpy.parameter import Parameter
from sensor_msgs.msg import JointState
from std_msgs.msg import Bool
from std_srvs.srv import Trigger


STALL_PROOF = {'pose_timeout_s': 5.0, 'joint_state_timeout_s': 5.0, 'max_sample_age_s': 0.0}
"""Monitor limits for tests about values, latching and data flow, not about timing: far above
this shared machine's stalls (up to ~0.3 s seen under the full suite; more than 1 s once in
CI), with the node-clock age check off (its bound is 1 s; the pairing and lag checks stay). The
timing rules have tests of their own (test_failsafe*.py)."""

PATIENT = {'pose_timeout_s': 60.0, 'joint_state_timeout_s': 60.0, 'max_sample_age_s': 0.0,
           'max_future_s': 1.0, 'max_stamp_skew_s': 0.5}
"""Input rules that no stall of a saturated machine can trip before a test's step: for tests of
real processes (or real executors) that need the monitor clean first and are about values,
latching, resets, names or data flow, not about timing. 60 s input timeouts, the node-clock age
check off (the stream's stamps are read from the same host clock), a pose may be up to 0.5 s
from its joint state (the lag check sees the order in which two subscriptions were served).
Run beside tools/cpu-load (8 busy processes on 2 cores). Tests about the timeouts run on the
fake clock (DrivenMonitor) or assert only what holds however late the scheduler runs."""

WAIT_S = 60.0
"""Bound of a wait for something that follows at once from what a test did (a message delivered
and judged, a service answered, a subscription matched, a process started): never reached
unless the step failed, so long that no saturated 2-core machine reaches it by slowness alone
(beside tools/cpu-load a monitor process starts in seconds, not a minute)."""


DEEP = {'sensor_qos_depth': 10000}
"""Input queues deeper than a whole replayed bag (TT2: 2,990 messages): a monitor that falls
behind on a busy machine judges every sample late instead of losing the oldest (a loss is
counted as stale input)."""


def patient_args(params: dict[str, typing.Any] | None = None) -> list[str]:
    """PATIENT (and params over it) as -p arguments, for a monitor process."""
    return ros_params({**PATIENT, **(params or {})})


JUMPY = {'max_actuator_speed_m_s': 100.0}
"""For tests whose samples jump between far poses (a safe pose, then a singular one 8 ms later)
to test something else than the glitch rule, which has tests of its own."""


def spin_until(executor: typing.Any, predicate: typing.Callable[[], bool], timeout: float,
               step: float = 0.01) -> bool:
    """Spin until predicate() is true or timeout (s) passes; return predicate()."""
    deadline = time.monotonic() + timeout
    while not predicate() and time.monotonic() < deadline:
        executor.spin_once(timeout_sec=step)
    return predicate()


def spin_for(executor: typing.Any, duration: float) -> None:
    deadline = time.monotonic() + duration
    while time.monotonic() < deadline:
        executor.spin_once(timeout_sec=0.005)


def drain(executor: typing.Any, size: typing.Callable[[], typing.Any],
          quiet_spins: int = 20, timeout: float = WAIT_S) -> bool:
    """
    Spin until what was sent has been taken: quiet_spins waits in a row found nothing new.

    size() is what the test's callbacks have recorded (e.g. the probe's list lengths); a wait
    (up to 0.05 s) that returns with nothing ready means nothing was pending for this
    executor, however late the process ran (a message already delivered is ready at once).
    For a graph whose senders are gone or done, before asserting on the last message. Return
    False if it was still growing after timeout (s).
    """
    deadline = time.monotonic() + timeout
    last, quiet = size(), 0
    while quiet < quiet_spins:
        if time.monotonic() > deadline:
            return False
        executor.spin_once(timeout_sec=0.05)
        now = size()
        quiet = quiet + 1 if now == last else 0
        last = now
    return True


def ros_params(params: dict[str, typing.Any]) -> list[str]:
    """Return the same overrides as command-line arguments (after --ros-args)."""
    return [arg for k, v in params.items() for arg in ('-p', f'{k}:={v}')]


def overrides(params: dict[str, typing.Any]) -> list[Parameter]:
    return [Parameter(k, value=v) for k, v in params.items()]


class Probe(Node):
    """Publishes mocap poses and joint states; records every status and stop message."""

    def __init__(self, context: typing.Any, namespace: str = '') -> None:
        super().__init__('probe', context=context, namespace=namespace)
        self.status: list[SingularityStatus] = []
        self.stops: list[bool] = []
        self.sent_stamps: list[int] = []
        self.pose_pub = self.create_publisher(PoseStamped, 'mocap/platform/pose', sensor_qos(50))
        self.joint_pub = self.create_publisher(JointState, 'joint_states', sensor_qos(50))
        self.create_subscription(SingularityStatus, 'singularity/status', self.status.append,
                                 STATUS_QOS)
        self.create_subscription(Bool, 'singularity/stop', lambda m: self.stops.append(m.data),
                                 STOP_QOS)

    def last_stop(self) -> bool | None:
        """Return the newest /singularity/stop value, None before the first one arrived."""
        return self.stops[-1] if self.stops else None

    def send_pose(self, x: np.ndarray, stamp_ns: int, y: float = 0.0,
                  quat: typing.Sequence[float] | None = None) -> None:
        msg = PoseStamped()
        msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(int(stamp_ns), 1_000_000_000)
        self.sent_stamps.append(int(stamp_ns))
        msg.header.frame_id = 'mocap'
        msg.pose.position.x, msg.pose.position.y, msg.pose.position.z = float(x[0]), y, float(x[1])
        q = quaternion_from_angles(x[2], x[3]) if quat is None else quat
        (msg.pose.orientation.x, msg.pose.orientation.y,
         msg.pose.orientation.z, msg.pose.orientation.w) = (float(v) for v in q)
        self.pose_pub.publish(msg)

    def send_joints(self, q: typing.Sequence[float], stamp_ns: int,
                    names: typing.Sequence[str] = ('q13', 'q23', 'q33', 'q42')) -> None:
        msg = JointState()
        msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(int(stamp_ns), 1_000_000_000)
        msg.name = list(names)
        msg.position = [float(v) for v in q]
        self.joint_pub.publish(msg)


BASE_S = 1000.0
"""Start of the fake clock (s) of DrivenMonitor: node clock and steady clock alike."""


def pose_msg(x: typing.Sequence[float], stamp_s: float, *, y: float = 0.0,
             quat: typing.Sequence[float] | None = None, frame_id: str = 'mocap') -> PoseStamped:
    msg = PoseStamped()
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(int(round(stamp_s * 1e9)),
                                                            1_000_000_000)
    msg.header.frame_id = frame_id
    msg.pose.position.x, msg.pose.position.y, msg.pose.position.z = float(x[0]), y, float(x[1])
    q = quaternion_from_angles(x[2], x[3]) if quat is None else quat
    (msg.pose.orientation.x, msg.pose.orientation.y,
     msg.pose.orientation.z, msg.pose.orientation.w) = (float(v) for v in q)
    return msg


def joint_msg(q: typing.Sequence[float], stamp_s: float,
              names: typing.Sequence[str] = ('q13', 'q23', 'q33', 'q42')) -> JointState:
    msg = JointState()
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(int(round(stamp_s * 1e9)),
                                                            1_000_000_000)
    msg.name = list(names)
    msg.position = [float(v) for v in q]
    return msg


def array_h(values: typing.Sequence[float], stamp_s: float, frame_id: str = '') -> PRArrayH:
    """
    Build the builders' pr_msgs/PRArrayH (x_mocap_sync, joint_position).

    Four values, stamped.
    """
    msg = PRArrayH()
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(int(round(stamp_s * 1e9)),
                                                            1_000_000_000)
    msg.header.frame_id = frame_id
    msg.data = [float(v) for v in values]
    return msg


class DrivenMonitor:
    """
    A real MonitorNode whose callbacks a test calls directly, on a fake clock.

    Both the node clock and the steady clock read `t`; it records every status and stop it
    publishes.
    """

    def __init__(self, context: typing.Any, params: dict[str, typing.Any],
                 t: float = BASE_S, record: bool = True) -> None:
        from pr_singularity_monitor.nodes.monitor import MonitorNode

        params = {**JUMPY, **params}
        self.state_file = params.get('state_file', '')
        self.destroyed = False
        self.t = t
        self.node_offset = 0.0             # node clock - steady clock (a restarted sim clock)
        # No parameter services and no /rosout: they cost most of a node's start-up time and
        # nothing here uses them (the stateful test starts thousands of nodes).
        self.node = MonitorNode(context=context, parameter_overrides=overrides(params),
                                start_parameter_services=False, enable_rosout=False)
        self.node._node_now = lambda: self.node_now
        self.node._steady_now = lambda: self.t
        self.status: list[SingularityStatus] = []
        self.stops: list[bool] = []
        self.node.status_pub.publish = ((lambda m: self.status.append(_copy_status(m))) if record
                                        else (lambda m: None))
        if not record:                     # thousands of sequences: keep the log readable
            self.node.get_logger().set_level(LoggingSeverity.FATAL)
        self.node.stop_pub.publish = lambda m: self.stops.append(m.data)

    @property
    def node_now(self) -> float:
        return self.t + self.node_offset

    @property
    def stop(self) -> bool:
        return self.node.core.latch.stopped

    def pose(self, x: typing.Sequence[float], stamp_s: float | None = None,
             **kw: typing.Any) -> None:
        self.node.on_pose(pose_msg(x, self.node_now if stamp_s is None else stamp_s, **kw))

    def joints(self, q: typing.Sequence[float], stamp_s: float | None = None,
               **kw: typing.Any) -> None:
        self.node.on_joint_state(joint_msg(q, self.node_now if stamp_s is None else stamp_s, **kw))

    def advance(self, dt: float) -> None:
        """Let dt pass; the watchdog runs as its timer would."""
        self.t += dt
        self.node.on_watchdog()

    def reset(self) -> Trigger.Response:
        return self.node.on_reset(Trigger.Request(), Trigger.Response())

    def accept_assembly_mode(self) -> Trigger.Response:
        return self.node.on_accept_assembly_mode(Trigger.Request(), Trigger.Response())

    def destroy(self) -> None:
        self.destroyed = True
        self.node.destroy_node()


def _copy_status(msg: SingularityStatus) -> SingularityStatus:
    """Copy what was published: the node reuses its status message object."""
    from rclpy.serialization import deserialize_message, serialize_message
    return deserialize_message(serialize_message(msg), SingularityStatus)


def replay_on_fake_clock(bag: typing.Any, *, rate: float = 1.0,
                         monitor_params: dict[str, typing.Any] | None = None,
                         topics: typing.Sequence[str] = (), faults: str = '',
                         duration_s: float = 0.0,
                         extra_nodes: typing.Callable[[typing.Any], typing.Sequence[Node]]
                         | None = None,
                         drain_s: float = 0.5,
                         on_end: typing.Callable[[], None] | None = None,
                         restamp: bool = True, publish_clock: bool = False, passes: int = 1,
                         **_ignored: typing.Any) -> typing.Any:
    """
    Run the graph of pipeline.replay_through_monitor on a fake clock: no scheduler involved.

    The same real nodes (a ReplayNode re-stamping the bag, a MonitorNode, the extra nodes, e.g.
    the incident recorder), the same parameters and the same PipelineRun back, but nothing
    goes over DDS and no executor spins: every message the replay sends reaches every
    subscription of the graph at its due time (recorded offset / rate), in order, and every
    node's timers (the monitor's watchdog, stop and diagnostics timers, the recorder's) run at
    their periods between the messages, all on one fake clock (the monitor's node and steady
    clocks, the other nodes' ROS clocks), which starts at BASE_S. Publishing delivers at once,
    as a lossless, zero-latency transport would; the graph runs drain_s (fake) more after the
    last message, then on_end(). A test on this clock asserts the rules' own timing exactly,
    however late this machine runs the process. The times in the PipelineRun are fake-clock
    seconds. restamp and publish_clock are the replay's parameters; passes > 1 plays the bag
    again right after its last message, as the replay's loop does. A monitor on use_sim_time
    keeps its node clock: /clock, as the replay publishes it (before each message).
    """
    import heapq
    import pathlib
    import tempfile

    from pr_singularity_monitor.nodes.monitor import MonitorNode
    from pr_singularity_monitor.nodes.pipeline import PipelineRun
    from pr_singularity_monitor.nodes.replay import ReplayNode
    import rclpy
    from rclpy.context import Context
    from rclpy.serialization import deserialize_message, serialize_message
    from rclpy.time import Time

    context = Context()
    rclpy.init(context=context)
    nodes: list[Node] = []
    state_dir = tempfile.TemporaryDirectory(prefix='pr-monitor-fake-clock-')
    now = [BASE_S]
    try:
        settings = {'sensor_qos_reliable': True, 'sensor_qos_depth': 1000,
                    'state_file': str(pathlib.Path(state_dir.name) / 'state.json'),
                    **(monitor_params or {})}
        monitor = MonitorNode(context=context, parameter_overrides=overrides(settings))
        nodes.append(monitor)
        if not settings.get('use_sim_time', False):
            monitor._node_now = lambda: now[0]
        monitor._steady_now = lambda: now[0]
        nodes.extend(extra_nodes(context) if extra_nodes is not None else ())
        replay = ReplayNode(context=context, parameter_overrides=overrides({
            'bag': str(bag), 'rate': float(rate), 'wait_for_subscribers_s': 0.0,
            'topics': ','.join(topics), 'faults': faults, 'duration_s': float(duration_s),
            'restamp': restamp, 'publish_clock': publish_clock}))
        nodes.append(replay)
        clocks = [node.get_clock() for node in nodes if node is not monitor]
        for clock in clocks:
            clock._set_ros_time_is_active(True)

        def set_now(t: float) -> None:
            now[0] = t
            for clock in clocks:
                clock.set_ros_time_override(Time(nanoseconds=int(round(t * 1e9))))
        set_now(BASE_S)
        run = PipelineRun([], [], [], [])
        subscribers: dict[str, list[typing.Any]] = {}
        for node in nodes:
            for sub in node.subscriptions:
                subscribers.setdefault(sub.topic_name, []).append(sub)

        def publisher(topic: str, msgtype: typing.Any) -> typing.Callable[[typing.Any], None]:
            def publish(msg: typing.Any) -> None:
                raw = msg if isinstance(msg, bytes) else serialize_message(msg)
                if topic == monitor.status_pub.topic_name:
                    run.statuses.append(deserialize_message(raw, msgtype))
                    run.status_rx.append(now[0])
                elif topic == monitor.stop_pub.topic_name:
                    run.stops.append((now[0], deserialize_message(raw, msgtype).data))
                for sub in subscribers.get(topic, ()):
                    sub.callback(raw if sub.raw else deserialize_message(raw, sub.msg_type))
            return publish
        for node in nodes:
            for pub in node.publishers:
                pub.publish = publisher(pub.topic_name, pub.msg_type)
        replay.restamp_base_ns = int(round(BASE_S * 1e9))    # the pass starts at the fake now
        replay.on_sent = lambda msg: run.sent.append((now[0], msg))
        # (due, order, k, item): a timer's n-th run at BASE_S + n periods, before a message
        # due at the same time (as the fault cases' watchdog runs)
        queue: list[tuple[float, int, int, typing.Any]] = []
        start = BASE_S
        for _ in range(passes):
            for msg in replay.messages:
                due = start + (msg.timestamp_ns - replay.t0) * 1e-9 / replay.rate
                queue.append((due, 1, len(queue), msg))
            start = due
        end = (queue[-1][0] if queue else BASE_S) + drain_s
        timers = [timer for node in nodes for timer in node.timers]
        for k, timer in enumerate(timers):
            queue.append((BASE_S + timer.timer_period_ns * 1e-9, 0, k, (timer, 1)))
        heapq.heapify(queue)
        while queue and queue[0][0] <= end:
            due, order, k, item = heapq.heappop(queue)
            set_now(due)
            if order == 1:
                replay._publish(item)
            else:
                timer, n = item
                timer.callback()
                heapq.heappush(queue, (BASE_S + (n + 1) * timer.timer_period_ns * 1e-9, 0, k,
                                       (timer, n + 1)))
        set_now(end)
        replay.done = True
        if on_end is not None:
            on_end()
        return run
    finally:
        for node in nodes:
            node.destroy_node()
        context.try_shutdown()
        state_dir.cleanup()
