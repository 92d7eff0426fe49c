"""The monitor's pr4dof input/output profile: the builders' own topics and types (pr_4dof).

Inputs: the pose as pr_msgs/PRArrayH on x_mocap_sync (data = x, z, theta, psi) or PRMocap on
x_coord_mocap, actuator lengths as PRArrayH on joint_position (q13 q23 q33 q42). Outputs beside
our status and stop: PROTS on ang_ots_med, PRFloatH on for_jac_det_med, the stop as PRBoolH.
The judging is the ros profile's (monitoring.core); this module only converts messages.
"""

from __future__ import annotations

import typing

from builtin_interfaces.msg import Time
from rclpy.node import Node
from rclpy.parameter import Parameter

from pr_msgs.msg import PRArrayH, PRBoolH, PRFloatH, PRMocap, PROTS

from ..errors import ConfigError
from ..importers.pr4dof_config import geometry_from_vector
from ..kinematics import Robot
from ..monitoring.core import MonitorCore, Status
from ..monitoring.pose_input import stamp_seconds
from ..monitoring.pr4dof import OTS_COLS, OTS_ROWS, mocap_stamp, ots_row_major
from .parameters import ParameterSpec
from .qos import RCLCPP_DEFAULT_QOS

POSE_INPUTS = ("sync", "mocap")

PARAMETERS = (
    ParameterSpec("robot_config_params", Parameter.Type.DOUBLE_ARRAY,
                  "pr4dof: the builders' own geometry parameter, their 11-vector R1 R2 R3 ds "
                  "beta_FB beta_FC Rm1 Rm2 Rm3 beta_MB beta_MC (m, rad); when set it replaces "
                  "geometry_file's base and platform (strokes and bounds stay geometry_file's)"),
    ParameterSpec("pr4dof_pose_input", "sync",
                  "input_profile pr4dof: sync = PRArrayH on x_mocap_sync_topic (the pose "
                  "re-stamped at each controller sample), mocap = PRMocap on x_coord_mocap_topic"),
    ParameterSpec("x_mocap_sync_topic", "x_mocap_sync", "pr4dof: synchronised mocap pose topic"),
    ParameterSpec("x_coord_mocap_topic", "x_coord_mocap", "pr4dof: raw mocap pose topic"),
    ParameterSpec("joint_position_topic", "joint_position",
                  "pr4dof: actuator lengths (PRArrayH, data = q13 q23 q33 q42, m)"),
    ParameterSpec("ang_ots_topic", "ang_ots_med", "pr4dof: PROTS output (six Omega, four OTS)"),
    ParameterSpec("for_jac_det_topic", "for_jac_det_med", "pr4dof: PRFloatH output (det_jd)"),
    ParameterSpec("pr4dof_stop_topic", "singularity_stop", "pr4dof: the stop flag as PRBoolH"),
    ParameterSpec("max_repeated_poses", 10,
                  "pr4dof sync input: STALE_INPUT after this many exactly repeated poses (the "
                  "synchroniser re-publishes the last mocap pose under fresh stamps when the "
                  "cameras drop out); 0 disables", 0, 100000),
)


def check(p: dict[str, typing.Any]) -> None:
    if p["pr4dof_pose_input"] not in POSE_INPUTS:
        raise ConfigError(f"pr4dof_pose_input must be one of {', '.join(POSE_INPUTS)}, got "
                          f"{p['pr4dof_pose_input']!r}")


def robot_from_params(robot: Robot, p: dict[str, typing.Any], logger: typing.Any) -> Robot:
    """The robot to monitor: robot_config_params, when set, wins over geometry_file (logged)."""
    vector = p.get("robot_config_params")
    if not vector:
        return robot
    if p["input_profile"] != "pr4dof":
        raise ConfigError("robot_config_params is read in input_profile pr4dof only; use "
                          "geometry_file (e.g. from import-geometry) in the ros profile")
    geometry = geometry_from_vector(vector, base=robot.geometry, name="robot_config_params")
    logger.info(f"geometry from robot_config_params {list(vector)} (wins over geometry_file "
                f"{p['geometry_file'] or '(Table 1)'}; strokes {list(geometry.q_min)}.."
                f"{list(geometry.q_max)} m from it)")
    return Robot(geometry)


def _time(seconds: float) -> Time:
    sec = int(seconds)
    return Time(sec=sec, nanosec=int(round((seconds - sec) * 1e9)) % 1_000_000_000)


class Pr4dofIo:
    """Subscriptions and publishers of the pr4dof profile, owned by the monitor node.

    publish_status(status, stamp) is the monitor's own; it is called first, then the lab's
    outputs follow for every sample whose indices were computed (a rejected sample has none:
    no number that could read safe is sent for it; the stop goes out on both stop topics)."""

    def __init__(self, node: Node, core: MonitorCore, p: dict[str, typing.Any],
                 publish_status: typing.Callable[[Status, typing.Any], None],
                 node_now: typing.Callable[[], float], steady_now: typing.Callable[[], float],
                 pose_events: typing.Any, joint_events: typing.Any) -> None:
        self.core, self.publish_status = core, publish_status
        self.node_now, self.steady_now = node_now, steady_now
        qos = RCLCPP_DEFAULT_QOS
        self.names = core.config.joint_names
        sync = p["pr4dof_pose_input"] == "sync"
        pose_topic = p["x_mocap_sync_topic"] if sync else p["x_coord_mocap_topic"]
        self.pose_sub = None
        if core.config.pose_source != "encoders":
            self.pose_sub = node.create_subscription(
                PRArrayH if sync else PRMocap, pose_topic,
                self.on_sync_pose if sync else self.on_mocap_pose, qos,
                event_callbacks=pose_events)
        self.joint_sub = node.create_subscription(PRArrayH, p["joint_position_topic"],
                                                  self.on_joint_position, qos,
                                                  event_callbacks=joint_events)
        self.ots_pub = node.create_publisher(PROTS, p["ang_ots_topic"], qos)
        self.det_pub = node.create_publisher(PRFloatH, p["for_jac_det_topic"], qos)
        self.stop_pub = node.create_publisher(PRBoolH, p["pr4dof_stop_topic"], qos)
        self.inputs = (p["joint_position_topic"] if self.pose_sub is None
                       else f"{pose_topic} + {p['joint_position_topic']}")
        self._ots = PROTS()
        self._ots.ots.rows, self._ots.ots.cols = OTS_ROWS, OTS_COLS
        self._det = PRFloatH()

    # --- inputs -------------------------------------------------------------------------

    def on_joint_position(self, msg: PRArrayH) -> None:
        now = self.node_now()
        st = msg.header.stamp
        status = self.core.on_joint_state(self.names, msg.data.tolist(), stamp_seconds(st),
                                          now, self.steady_now())
        if status is not None:
            self._out(status, st, msg.header.frame_id, now)

    def on_sync_pose(self, msg: PRArrayH) -> None:
        now = self.node_now()
        st = msg.header.stamp
        status = self.core.on_robot_pose(stamp_seconds(st), tuple(msg.data.tolist()), now,
                                         self.steady_now())
        if status is not None:
            self._out(status, st, msg.header.frame_id, now)

    def on_mocap_pose(self, msg: PRMocap) -> None:
        now = self.node_now()
        h = msg.header.stamp
        stamp = mocap_stamp(stamp_seconds(h), stamp_seconds(msg.current_time))
        status = self.core.on_robot_pose(stamp, tuple(msg.x_coord.data.tolist()), now,
                                         self.steady_now())
        if status is not None:
            self._out(status, h if h.sec or h.nanosec else _time(stamp), msg.header.frame_id,
                      now)

    # --- outputs ------------------------------------------------------------------------

    def _out(self, status: Status, stamp: Time, frame_id: str, received: float) -> None:
        """Our status first; then, as the builders' ang_ots and for_jac nodes fill them (header
        stamp and frame_id of the input, init_time = receipt, current_time = publish)."""
        self.publish_status(status, stamp)
        if not status.w:
            return
        init_time = _time(received)
        m = self._ots
        m.header.stamp, m.header.frame_id, m.init_time = stamp, frame_id, init_time
        m.ots_ang[:] = status.omega_deg
        m.ots.data = ots_row_major(status.w, status.v, status.det_jd)
        d = self._det
        d.header.stamp, d.header.frame_id, d.init_time = stamp, frame_id, init_time
        d.data = status.det_jd
        m.current_time = d.current_time = _time(self.node_now())
        self.ots_pub.publish(m)
        self.det_pub.publish(d)

    def publish_stop(self, stopped: bool) -> None:
        msg = PRBoolH(data=stopped)
        msg.header.stamp = msg.init_time = msg.current_time = _time(self.node_now())
        self.stop_pub.publish(msg)
