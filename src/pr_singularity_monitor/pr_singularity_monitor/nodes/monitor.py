"""The monitor node: mocap pose + joint states in, singularity status and latched stop flag out.

Callbacks only convert messages and call the pure logic in pose_input, assess and decision.
"""

from __future__ import annotations

import math
import sys
import time
import typing

import numpy as np
import rclpy
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import PoseStamped
from rclpy.clock import Clock, ClockType
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.event_handler import SubscriptionEventCallbacks
from rclpy.node import Node
from sensor_msgs.msg import JointState
from std_msgs.msg import Bool
from std_srvs.srv import Trigger

from pr_msgs.msg import SingularityLimits, SingularityStatus

from ..assembly import BranchTracker
from ..assess import Assessment, InputTolerances, assess
from ..decision import Level, Limits, LimitsError, Reason, StopLatch, reason_text
from ..errors import ConfigError
from ..kinematics import GeometryError, Robot
from ..pose_input import (
    InputError,
    PlatformPose,
    Transform,
    joint_lengths,
    platform_pose,
    stamp_seconds,
)
from ..stamps import JointHistory, StampPolicy, StampTracker, skew_problem
from .episodes import EpisodeLog
from .parameters import ParameterSpec, declare_all
from .qos import DIAGNOSTICS_QOS, STATUS_QOS, STOP_QOS, sensor_qos

NODE_NAME = "singularity_monitor"
IDENTITY = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0]

PARAMETERS = (
    ParameterSpec("pose_topic", "/mocap/platform/pose",
                  "geometry_msgs/PoseStamped of the tracked platform rigid body (sensor-data QoS)"),
    ParameterSpec("joint_states_topic", "/joint_states",
                  "sensor_msgs/JointState with the actuator lengths (m), sensor-data QoS"),
    ParameterSpec("joint_names", ["q13", "q23", "q33", "q42"],
                  "JointState names of the actuators of limbs 1..4, matched by name"),
    ParameterSpec("base_frame_id", "base_link", "frame_id of the robot base O_f in published status"),
    ParameterSpec("mocap_frame_id", "",
                  "required frame_id of incoming poses; empty accepts any frame"),
    ParameterSpec("mocap_to_base", IDENTITY,
                  "static transform of the mocap frame in the base frame [x y z (m) qx qy qz qw]"),
    ParameterSpec("body_to_platform", IDENTITY,
                  "transform from the tracked rigid body to O_m [x y z (m) qx qy qz qw]"),
    ParameterSpec("geometry_file", "", "robot geometry YAML; empty = shipped Table 1 geometry"),
    ParameterSpec("det_jd_limit", 0.015, "stop when |det_jd| is below this (dimensionless)",
                  1e-6, 0.999),
    ParameterSpec("omega_limit_deg", 1.80, "stop when min Omega_ij is below this (deg)", 1e-3, 89.0),
    ParameterSpec("warn_margin", 0.2, "WARN below (1 + margin) * limit (fraction)", 0.0, 10.0),
    ParameterSpec("assembly_mode", 0,
                  "expected sign of det_jd: +1 or -1, or 0 to learn it from the first valid pose",
                  -1, 1),
    ParameterSpec("y_offset_max_m", 0.01, "reject poses with |y| of O_m above this (m)", 1e-6, 1.0),
    ParameterSpec("off_model_max_deg", 3.0,
                  "reject poses whose rotation leaves Ry*Rz by more than this (deg)", 1e-3, 90.0),
    ParameterSpec("ik_residual_max_m", 0.01,
                  "stop when max |q_IK(pose) - q_encoders| exceeds this (m)", 1e-6, 1.0),
    ParameterSpec("branch_tolerance_m", 0.02,
                  "stop (ASSEMBLY_MODE) when the measured O_m is further than this from the "
                  "starting assembly branch at the encoder lengths (m)", 1e-4, 1.0),
    ParameterSpec("branch_tolerance_deg", 5.0,
                  "the same for the angles theta, psi (deg)", 1e-2, 90.0),
    ParameterSpec("pose_timeout_s", 0.05, "stop when no pose arrived for this long (s)", 1e-3, 60.0),
    ParameterSpec("joint_state_timeout_s", 0.05,
                  "stop when no joint state arrived for this long (s)", 1e-3, 60.0),
    ParameterSpec("max_future_s", 0.1,
                  "reject input stamps later than now + this (s, node clock)", 0.0, 3600.0),
    ParameterSpec("max_stamp_skew_s", 0.05,
                  "reject a pose whose stamp differs from its joint state's by more (s)", 1e-4, 10.0),
    ParameterSpec("watchdog_period_s", 0.01, "steady-clock watchdog period (s)", 1e-4, 10.0),
    ParameterSpec("stop_publish_rate_hz", 20.0, "rate at which /singularity/stop is republished (Hz)",
                  0.1, 1000.0),
    ParameterSpec("diagnostics_period_s", 1.0, "period of /diagnostics messages (s)", 0.01, 60.0),
    ParameterSpec("calibration_source", "",
                  "provenance of the limits (written by the calibrate tool), logged at start"),
    ParameterSpec("sensor_qos_depth", 10, "history depth of the pose and joint-state subscriptions",
                  1, 1000),
    ParameterSpec("sensor_qos_reliable", False,
                  "subscribe to the inputs with reliable QoS instead of best effort (lossless "
                  "replays, e.g. in CI); the publishers must then be reliable too"),
)

STATUS_TOPIC = "/singularity/status"
STOP_TOPIC = "/singularity/stop"
RESET_SERVICE = "/singularity/reset"
DIAGNOSTICS_TOPIC = "/diagnostics"


class MonitorNode(Node):
    """Publishes one SingularityStatus per pose and the latched stop flag."""

    def __init__(self, **kwargs: typing.Any) -> None:
        super().__init__(NODE_NAME, **kwargs)
        p = declare_all(self, PARAMETERS)
        try:
            self.robot = Robot.from_yaml(p["geometry_file"]) if p["geometry_file"] else Robot.default()
            self.limits = Limits(p["det_jd_limit"], p["omega_limit_deg"], p["warn_margin"])
            self.tolerances = InputTolerances(p["y_offset_max_m"], p["off_model_max_deg"],
                                              p["ik_residual_max_m"])
            self.mocap_to_base = Transform.from_xyz_quat(p["mocap_to_base"])
            self.body_to_platform = Transform.from_xyz_quat(p["body_to_platform"])
        except (GeometryError, LimitsError, InputError) as err:
            raise ConfigError(str(err)) from err
        names = list(p["joint_names"])
        if len(names) != 4 or len(set(names)) != 4 or not all(names):
            raise ConfigError(f"joint_names needs 4 distinct non-empty names, got {names}")
        self.joint_names = names
        self.base_frame_id = p["base_frame_id"]
        self.mocap_frame_id = p["mocap_frame_id"]
        self.mode_sign = int(p["assembly_mode"])
        self.pose_timeout = p["pose_timeout_s"]
        self.joint_timeout = p["joint_state_timeout_s"]
        self.stamp_policy = StampPolicy(p["max_future_s"], p["max_stamp_skew_s"])
        self.pose_stamps = StampTracker("pose")
        self.joint_stamps = StampTracker("joint state")
        self.joint_history = JointHistory()
        self.publishers_seen = {"pose": False, "joint_states": False}

        self.branch = BranchTracker(self.robot, p["branch_tolerance_m"], p["branch_tolerance_deg"])
        self.latch = StopLatch()
        self.episodes = EpisodeLog(self.get_logger())
        self.last_pose_rx: float | None = None
        self.last_joint_rx: float | None = None
        self.last: Assessment | None = None
        self.counts = {"poses": 0, "joint_states": 0, "rejected": 0}
        self._diag_counts = dict(self.counts)
        self._diag_time = time.monotonic()

        steady = Clock(clock_type=ClockType.STEADY_TIME)
        input_qos = sensor_qos(p["sensor_qos_depth"], reliable=p["sensor_qos_reliable"])
        self.status_pub = self.create_publisher(SingularityStatus, STATUS_TOPIC, STATUS_QOS)
        self.stop_pub = self.create_publisher(Bool, STOP_TOPIC, STOP_QOS)
        self.diag_pub = self.create_publisher(DiagnosticArray, DIAGNOSTICS_TOPIC, DIAGNOSTICS_QOS)
        events = SubscriptionEventCallbacks(incompatible_qos=self.on_incompatible_qos)
        self.pose_sub = self.create_subscription(PoseStamped, p["pose_topic"], self.on_pose,
                                                 input_qos, event_callbacks=events)
        self.joint_sub = self.create_subscription(JointState, p["joint_states_topic"],
                                                  self.on_joint_state, input_qos,
                                                  event_callbacks=events)
        self.create_service(Trigger, RESET_SERVICE, self.on_reset)
        self.create_timer(p["watchdog_period_s"], self.on_watchdog, clock=steady)
        self.create_timer(1.0 / p["stop_publish_rate_hz"], self.publish_stop, clock=steady)
        self.create_timer(p["diagnostics_period_s"], self.publish_diagnostics, clock=steady)
        self.publish_stop()
        self.get_logger().info(
            f"monitoring {p['pose_topic']} + {p['joint_states_topic']} "
            f"(joints {', '.join(names)}); limits |det_jd| {self.limits.det_jd_limit}, "
            f"Omega {self.limits.omega_limit_deg} deg "
            f"({p['calibration_source'] or 'paper defaults'}); "
            "stop asserted until both inputs arrive")

    # --- callbacks -------------------------------------------------------------------------

    def on_joint_state(self, msg: JointState) -> None:
        self.counts["joint_states"] += 1
        stamp = stamp_seconds(msg.header.stamp.sec, msg.header.stamp.nanosec)
        try:
            q = joint_lengths(msg.name, msg.position, self.joint_names)
            problem = self.joint_stamps.check(stamp, self._now(), self.stamp_policy)
            if problem:
                raise InputError(problem)
        except InputError as err:
            self.counts["rejected"] += 1
            self.episodes.set("joint_state_input", True, f"joint state rejected: {err}")
            self._stop_now(Reason.BAD_INPUT)
            return
        self.episodes.set("joint_state_input", False)
        self.joint_history.add(stamp, q)
        self.last_joint_rx = time.monotonic()

    def on_pose(self, msg: PoseStamped) -> None:
        self.counts["poses"] += 1
        now = time.monotonic()
        self.last_pose_rx = now
        measured, q_measured, error = self._convert(msg)
        if measured is None:
            self.counts["rejected"] += 1
            self.episodes.set("pose_input", True, f"pose rejected: {error}")
            self._stop_now(Reason.BAD_INPUT)
            self._publish_rejected(msg, error)
            return
        self.episodes.set("pose_input", False)
        stale = Reason.NONE
        if q_measured is not None and now - self.last_joint_rx > self.joint_timeout:
            stale = Reason.STALE_INPUT
        result = assess(self.robot, measured, q_measured, limits=self.limits,
                        tolerances=self.tolerances, mode_sign=self.mode_sign)
        reason = result.reason | stale
        if q_measured is not None and not (result.reason & (Reason.BAD_INPUT | Reason.IK_MISMATCH)):
            gap_m, gap_rad, on_branch = self.branch.update(measured.x, q_measured)
            if not on_branch:
                reason |= Reason.ASSEMBLY_MODE
                result = result._replace(detail=(result.detail + "; " if result.detail else "")
                                         + f"pose {gap_m * 1000:.1f} mm / "
                                         f"{math.degrees(gap_rad):.1f} deg off the starting "
                                         "assembly branch")
        level = Level.STOP if reason else result.level
        result = result._replace(level=level, reason=reason)
        if self.mode_sign == 0 and level != Level.STOP and result.det_jd != 0.0:
            self.mode_sign = 1 if result.det_jd > 0 else -1
            self.get_logger().info(f"assembly mode locked: det_jd sign {self.mode_sign:+d}")
        self.last = result
        was_stopped = self.latch.stopped
        self.latch.update(level, reason)
        self.episodes.set("unsafe", level == Level.STOP and reason != Reason.NO_DATA,
                          f"STOP: {reason_text(reason)} {result.detail}".strip())
        self.status_pub.publish(self._status(msg, result))
        if self.latch.stopped != was_stopped:
            self.publish_stop()

    def on_watchdog(self) -> None:
        now = time.monotonic()
        stale = []
        if self.last_pose_rx is not None and now - self.last_pose_rx > self.pose_timeout:
            stale.append(f"pose silent {now - self.last_pose_rx:.3f} s")
        if self.last_joint_rx is not None and now - self.last_joint_rx > self.joint_timeout:
            stale.append(f"joint states silent {now - self.last_joint_rx:.3f} s")
        for key, sub in (("pose", self.pose_sub), ("joint_states", self.joint_sub)):
            if sub.get_publisher_count() > 0:
                self.publishers_seen[key] = True
            elif self.publishers_seen[key]:
                stale.append(f"{key} publisher gone")
        self.episodes.set("stale", bool(stale), "STOP: stale input: " + ", ".join(stale))
        if stale:
            self._stop_now(Reason.STALE_INPUT)

    def on_incompatible_qos(self, event: typing.Any) -> None:
        """A publisher on an input topic whose QoS cannot match: its data will never arrive."""
        self.episodes.set("incompatible_qos", True,
                          f"an input publisher has incompatible QoS (policy "
                          f"{event.last_policy_kind}); its data cannot be received")

    def on_reset(self, _request: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        now = time.monotonic()
        fresh = (self.last is not None and self.last_pose_rx is not None
                 and self.last_joint_rx is not None
                 and now - self.last_pose_rx <= self.pose_timeout
                 and now - self.last_joint_rx <= self.joint_timeout)
        level = self.last.level if fresh else None
        reason = self.last.reason if self.last is not None else Reason.NO_DATA
        response.success, response.message = self.latch.reset(level, reason)
        self.get_logger().info(f"reset requested: {response.message}")
        self.publish_stop()
        return response

    # --- publishing ------------------------------------------------------------------------

    def publish_stop(self) -> None:
        self.stop_pub.publish(Bool(data=self.latch.stopped))

    def _stop_now(self, reason: Reason) -> None:
        if not self.latch.stopped or not (self.latch.latched & reason):
            self.latch.update(Level.STOP, reason)
            self.publish_stop()

    def _now(self) -> float:
        return self.get_clock().now().nanoseconds * 1e-9

    def _convert(self, msg: PoseStamped) -> tuple[PlatformPose | None, np.ndarray | None, str]:
        """The pose in robot coordinates and the joint state nearest to it in time, or why not."""
        if self.mocap_frame_id and msg.header.frame_id != self.mocap_frame_id:
            return None, None, f"frame '{msg.header.frame_id}' is not '{self.mocap_frame_id}'"
        stamp = stamp_seconds(msg.header.stamp.sec, msg.header.stamp.nanosec)
        nearest = self.joint_history.nearest(stamp)
        problem = (self.pose_stamps.check(stamp, self._now(), self.stamp_policy)
                   or skew_problem(stamp, None if nearest is None else nearest[0],
                                   self.stamp_policy))
        if problem:
            return None, None, problem
        pos, ori = msg.pose.position, msg.pose.orientation
        try:
            measured = platform_pose((pos.x, pos.y, pos.z), (ori.x, ori.y, ori.z, ori.w),
                                     self.mocap_to_base, self.body_to_platform)
        except InputError as err:
            return None, None, str(err)
        return measured, None if nearest is None else nearest[1], ""

    def _limits_msg(self) -> SingularityLimits:
        return SingularityLimits(det_jd_limit=self.limits.det_jd_limit,
                                 omega_limit_deg=self.limits.omega_limit_deg,
                                 warn_margin=self.limits.warn_margin,
                                 assembly_mode_sign=self.mode_sign)

    def _status(self, msg: PoseStamped, r: Assessment) -> SingularityStatus:
        reason = r.reason
        if self.latch.stopped and r.level != Level.STOP:
            reason |= Reason.LATCHED
        text = reason_text(reason)
        if reason & Reason.LATCHED:
            text += f" (latched: {reason_text(self.latch.latched)})"
        if r.detail:
            text += f": {r.detail}"
        out = SingularityStatus()
        out.header.stamp = msg.header.stamp
        out.header.frame_id = self.base_frame_id
        out.det_jd, out.det_jd_raw = r.det_jd, r.det_jd_raw
        out.omega_deg = [float(v) for v in r.omega_deg]
        out.dominant_pair = list(r.dominant_pair)
        out.omega_min_deg, out.linear_gap = r.omega_min_deg, r.linear_gap
        out.pose = [float(v) for v in r.pose]
        out.q = [float(v) for v in r.q]
        out.ik_residual = r.ik_residual
        out.level = int(Level.STOP if self.latch.stopped else r.level)
        out.stop = self.latch.stopped
        out.reason = int(reason)
        out.latched_reason = int(self.latch.latched)
        out.reason_text = text
        out.limits = self._limits_msg()
        return out

    def _publish_rejected(self, msg: PoseStamped, error: str) -> None:
        out = SingularityStatus()
        out.header.stamp = msg.header.stamp
        out.header.frame_id = self.base_frame_id
        nan = math.nan
        out.det_jd = out.det_jd_raw = out.omega_min_deg = out.linear_gap = out.ik_residual = nan
        out.omega_deg = [nan] * 6
        out.pose = [nan] * 4
        out.q = [nan] * 4
        out.level = int(Level.STOP)
        out.stop = True
        out.reason = int(Reason.BAD_INPUT)
        out.latched_reason = int(self.latch.latched)
        out.reason_text = f"BAD_INPUT: {error}"
        out.limits = self._limits_msg()
        self.status_pub.publish(out)

    def publish_diagnostics(self) -> None:
        now = time.monotonic()
        dt = max(now - self._diag_time, 1e-9)
        rates = {k: (self.counts[k] - self._diag_counts[k]) / dt for k in self.counts}
        self._diag_counts, self._diag_time = dict(self.counts), now
        status = DiagnosticStatus(name=f"{NODE_NAME}: Type II singularity", hardware_id="3UPS+RPU")
        if self.last_pose_rx is None or self.last_joint_rx is None:
            status.level, status.message = DiagnosticStatus.ERROR, "no data"
        elif self.episodes.active("stale"):
            status.level, status.message = DiagnosticStatus.STALE, "stale input"
        elif self.latch.stopped:
            status.level = DiagnosticStatus.ERROR
            status.message = f"stop latched: {reason_text(self.latch.latched)}"
        elif self.last is not None and self.last.level == Level.WARN:
            status.level, status.message = DiagnosticStatus.WARN, "near the singularity limits"
        else:
            status.level, status.message = DiagnosticStatus.OK, "ok"
        values = {
            "stop": str(self.latch.stopped),
            "pose_rate_hz": f"{rates['poses']:.1f}",
            "joint_state_rate_hz": f"{rates['joint_states']:.1f}",
            "pose_age_s": _age(now, self.last_pose_rx),
            "joint_state_age_s": _age(now, self.last_joint_rx),
            "rejected_total": str(self.counts["rejected"]),
            "det_jd_limit": str(self.limits.det_jd_limit),
            "omega_limit_deg": str(self.limits.omega_limit_deg),
            "assembly_mode_sign": str(self.mode_sign),
        }
        if self.last is not None:
            values.update(det_jd=f"{self.last.det_jd:.5f}",
                          omega_min_deg=f"{self.last.omega_min_deg:.3f}",
                          dominant_pair="{}{}".format(*self.last.dominant_pair))
        status.values = [KeyValue(key=k, value=v) for k, v in values.items()]
        array = DiagnosticArray(status=[status])
        array.header.stamp = self.get_clock().now().to_msg()
        self.diag_pub.publish(array)


def _age(now: float, then: float | None) -> str:
    return "never" if then is None else f"{now - then:.3f}"


def main(args: list[str] | None = None) -> int:
    """`ros2 run pr_singularity_monitor monitor [--ros-args ...]`; exit 1 on bad configuration."""
    rclpy.init(args=args)
    node = None
    try:
        node = MonitorNode()
        executor = SingleThreadedExecutor()
        executor.add_node(node)
        executor.spin()
    except ConfigError as err:
        print(f"{NODE_NAME}: configuration error: {err}", file=sys.stderr)
        return 1
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return 0
