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
The monitor's pr4dof input/output profile: the builders' own topics and types (pr_4dof).

Inputs: the pose as pr_msgs/PRArrayH on x_mocap_sync (data = x, z, theta, psi), PRMocap on
x_coord_mocap, or PRArrayH on x_coord (forward kinematics of the encoders), actuator lengths as
PRArrayH on joint_position (q13 q23 q33 q42). Outputs beside our status and stop: PROTS on
ang_ots_med, PRFloatH on for_jac_det_med, PRMatH on for_jac_med and for_jac_invT_med (as their
for_jac node fills them), the stop as PRBoolH, and the two signals their nodes obey:
singularity_external_stop (std_msgs/Bool for their reference generators' external_stop: the
latched stop, withheld only before anything was judged, see monitoring.arming) and singularity_ok
(PRBoolH, true = OK, their sing_pin sense, for their admittance nodes' activation_pin).
The judging is the ros profile's (monitoring.core); this module only converts messages.
"""

from __future__ import annotations

import typing

from builtin_interfaces.msg import Time
import numpy as np
from pr_msgs.msg import PRArrayH, PRBoolH, PRFloatH, PRMatH, PRMocap, PROTS
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from std_msgs.msg import Bool

from .parameters import ParameterSpec
from .qos import RCLCPP_DEFAULT_QOS, stop_deadline_s, with_deadline
from ..errors import ConfigError
from ..importers.pr4dof_config import geometry_from_vector
from ..kinematics import Robot
from ..monitoring import arming
from ..monitoring.core import MonitorCore, Status
from ..monitoring.decision import Reason
from ..monitoring.pose_input import stamp_seconds
from ..monitoring.pr4dof import forward_jacobian, mocap_stamp, OTS_COLS, ots_row_major, OTS_ROWS

POSE_INPUTS = ('sync', 'mocap', 'coord')

ARMED_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                       reliability=ReliabilityPolicy.RELIABLE,
                       durability=DurabilityPolicy.TRANSIENT_LOCAL)
"""Latched: a late subscriber (a launch file waiting for the monitor) sees whether it judged."""

PARAMETERS = (
    ParameterSpec('robot_config_params', Parameter.Type.DOUBLE_ARRAY,
                  "pr4dof: the builders' own geometry parameter, their 11-vector R1 R2 R3 ds "
                  'beta_FB beta_FC Rm1 Rm2 Rm3 beta_MB beta_MC (m, rad); when set it replaces '
                  "geometry_file's base and platform (strokes and bounds stay geometry_file's)"),
    ParameterSpec('pr4dof_pose_input', 'sync',
                  'input_profile pr4dof: sync = PRArrayH on x_mocap_sync_topic (the pose '
                  're-stamped at each controller sample), mocap = PRMocap on x_coord_mocap_topic, '
                  'coord = PRArrayH on x_coord_topic (forward kinematics of the encoders: its '
                  'values repeat at standstill, so no repeated-pose check)'),
    ParameterSpec('x_mocap_sync_topic', 'x_mocap_sync', 'pr4dof: synchronised mocap pose topic'),
    ParameterSpec('x_coord_mocap_topic', 'x_coord_mocap', 'pr4dof: raw mocap pose topic'),
    ParameterSpec('x_coord_topic', 'x_coord',
                  'pr4dof coord input: their forward-kinematics pose (PRArrayH x z theta psi)'),
    ParameterSpec('for_jac_topic', 'for_jac_med',
                  'pr4dof: PRMatH output, dq/dX 4 x 4 row-major as their for_jac fills it'),
    ParameterSpec('for_jac_invT_topic', 'for_jac_invT_med',
                  'pr4dof: PRMatH output, (dq/dX)^-T 4 x 4 row-major (their for_jac_invT)'),
    ParameterSpec('external_stop_topic', 'singularity_external_stop',
                  "pr4dof: std_msgs/Bool for their reference generators' external_stop (latched "
                  'by them on the first true): the latched stop, false only before the first '
                  'input was judged (and no latch restored); true as the last word'),
    ParameterSpec('ok_topic', 'singularity_ok',
                  'pr4dof: PRBoolH, true = OK (judged and not stopped), their sing_pin sense, '
                  "for their admittance nodes' activation_pin"),
    ParameterSpec('armed_topic', 'singularity/armed',
                  'pr4dof: latched std_msgs/Bool, true once the monitor has judged an input or '
                  'restored a latch (from then on every stop reaches the external stop topic)'),
    ParameterSpec('joint_position_topic', 'joint_position',
                  'pr4dof: actuator lengths (PRArrayH, data = q13 q23 q33 q42, m)'),
    ParameterSpec('ang_ots_topic', 'ang_ots_med', 'pr4dof: PROTS output (six Omega, four OTS)'),
    ParameterSpec('for_jac_det_topic', 'for_jac_det_med', 'pr4dof: PRFloatH output (det_jd)'),
    ParameterSpec('pr4dof_stop_topic', 'singularity_stop', 'pr4dof: the stop flag as PRBoolH'),
    ParameterSpec('max_repeated_poses', 10,
                  'pr4dof sync input: STALE_INPUT after this many exactly repeated poses (the '
                  'synchroniser re-publishes the last mocap pose under fresh stamps when the '
                  'cameras drop out); 0 disables', 0, 100000),
)


def check(p: dict[str, typing.Any]) -> None:
    if p['pr4dof_pose_input'] not in POSE_INPUTS:
        raise ConfigError(f"pr4dof_pose_input must be one of {', '.join(POSE_INPUTS)}, got "
                          f"{p['pr4dof_pose_input']!r}")


def robot_from_params(robot: Robot, p: dict[str, typing.Any], logger: typing.Any) -> Robot:
    """
    Return the robot to monitor.

    robot_config_params, when set, wins over geometry_file (logged).
    """
    vector = p.get('robot_config_params')
    if not vector:
        return robot
    if p['input_profile'] != 'pr4dof':
        raise ConfigError('robot_config_params is read in input_profile pr4dof only; use '
                          'geometry_file (e.g. from import-geometry) in the ros profile')
    geometry = geometry_from_vector(vector, base=robot.geometry, name='robot_config_params')
    text = (f'geometry from robot_config_params {list(vector)} (wins over geometry_file '
            f"{p['geometry_file'] or '(Table 1)'}); strokes {list(geometry.q_min)}.."
            f"{list(geometry.q_max)} m from {p['geometry_file'] or 'the Table 1 defaults'}")
    if p['geometry_file']:
        logger.info(text)
    else:
        # their 11-vector has no strokes: say loudly that these are not the build's
        logger.warning(text + ", NOT this build's: pass geometry_file from import-geometry "
                       "(their q_lim) for the build's strokes")
    return Robot(geometry)


def _time(seconds: float) -> Time:
    sec = int(seconds)
    return Time(sec=sec, nanosec=int(round((seconds - sec) * 1e9)) % 1_000_000_000)


class Pr4dofIo:
    """
    Subscriptions and publishers of the pr4dof profile, owned by the monitor node.

    publish_status(status, stamp) is the monitor's own; it is called first, then the lab's
    outputs follow for every sample whose indices were computed (a rejected sample has none:
    no number that could read safe is sent for it; the stop goes out on both stop topics).
    """

    def __init__(self, node: Node, core: MonitorCore, p: dict[str, typing.Any],
                 publish_status: typing.Callable[[Status, typing.Any], None],
                 node_now: typing.Callable[[], float], steady_now: typing.Callable[[], float],
                 pose_events: typing.Any, joint_events: typing.Any,
                 stop_events: typing.Any = None) -> None:
        self.core, self.publish_status = core, publish_status
        self.node_now, self.steady_now = node_now, steady_now
        qos = RCLCPP_DEFAULT_QOS
        self.names = core.config.joint_names
        kind = p['pr4dof_pose_input']
        mocap = kind == 'mocap'
        pose_topic = {'sync': p['x_mocap_sync_topic'], 'mocap': p['x_coord_mocap_topic'],
                      'coord': p['x_coord_topic']}[kind]
        self.pose_sub = None
        if core.config.pose_source != 'encoders':
            self.pose_sub = node.create_subscription(
                PRMocap if mocap else PRArrayH, pose_topic,
                self.on_mocap_pose if mocap else self.on_sync_pose, qos,
                event_callbacks=pose_events)
        self.joint_sub = node.create_subscription(PRArrayH, p['joint_position_topic'],
                                                  self.on_joint_position, qos,
                                                  event_callbacks=joint_events)
        self.ots_pub = node.create_publisher(PROTS, p['ang_ots_topic'], qos)
        self.det_pub = node.create_publisher(PRFloatH, p['for_jac_det_topic'], qos)
        # the stop-like outputs offer the stop topic's deadline (docs/nodes.md): a subscriber
        # asking for it is told when the monitor dies; their rclcpp defaults still match
        stop_like = with_deadline(qos, stop_deadline_s(p['stop_publish_rate_hz']))
        self.stop_pub = node.create_publisher(PRBoolH, p['pr4dof_stop_topic'], stop_like,
                                              event_callbacks=stop_events)
        self.jac_pub = node.create_publisher(PRMatH, p['for_jac_topic'], qos)
        self.jac_inv_t_pub = node.create_publisher(PRMatH, p['for_jac_invT_topic'], qos)
        self.external_pub = node.create_publisher(Bool, p['external_stop_topic'], stop_like,
                                                  event_callbacks=stop_events)
        self.ok_pub = node.create_publisher(PRBoolH, p['ok_topic'], stop_like,
                                            event_callbacks=stop_events)
        self.armed_pub = node.create_publisher(Bool, p['armed_topic'], ARMED_QOS)
        self.logger = node.get_logger()
        self._base = core.robot.geometry.base_points.tolist()
        self._plat = core.robot.geometry.platform_points.tolist()
        if core.latch.stopped and core.latch.latched & Reason.LATCHED:
            self.logger.warning('a stop latched by a previous run goes out on '
                                f"{p['external_stop_topic']} at once")
        self._armed_sent: bool | None = None
        self._publish_armed()
        self.inputs = (p['joint_position_topic'] if self.pose_sub is None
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
        """
        Publish our status first; then the builders' messages.

        As the builders' ang_ots and for_jac nodes fill them: header stamp and frame_id of the
        input, init_time = receipt, current_time = publish.
        """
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
        self._publish_jacobian(status, stamp, frame_id, init_time)

    def _publish_jacobian(self, status: Status, stamp: Time, frame_id: str,
                          init_time: Time) -> None:
        """dq/dX at the judged pose and its inverse transpose, 4 x 4 row-major (for_jac.cpp)."""
        jac = np.array(forward_jacobian(self._base, self._plat, status.pose))
        with np.errstate(all='ignore'):
            try:
                inv_t = np.linalg.inv(jac).T
            except np.linalg.LinAlgError:
                inv_t = np.full((4, 4), np.nan)      # singular: no number that could read safe
        now = _time(self.node_now())
        for pub, mat in ((self.jac_pub, jac), (self.jac_inv_t_pub, inv_t)):
            msg = PRMatH(rows=4, cols=4, data=[float(v) for v in mat.reshape(-1)])
            msg.header.stamp, msg.header.frame_id = stamp, frame_id
            msg.init_time, msg.current_time = init_time, now
            pub.publish(msg)

    def _publish_armed(self) -> None:
        judged = self.core.latch.armed
        if self._armed_sent is not judged:
            self.armed_pub.publish(Bool(data=judged))
            self._armed_sent = judged

    def publish_stop(self, stopped: bool, last_word: bool = False) -> None:
        """
        Publish our PRBoolH stop, the external stop and the OK pin.

        The external stop is withheld (false) only before anything was judged; last_word sends
        true on all three stop senses whatever the latch says (the process is ending).
        """
        judged = self.core.latch.armed
        if not last_word and self._armed_sent is not judged:
            if judged:
                self.logger.info('first input judged: from now on every stop reaches '
                                 f'{self.external_pub.topic_name} at once')
            self._publish_armed()
        stopped = stopped or last_word
        now = _time(self.node_now())
        msg = PRBoolH(data=stopped)
        msg.header.stamp = msg.init_time = msg.current_time = now
        self.stop_pub.publish(msg)
        self.external_pub.publish(Bool(data=arming.external_stop(stopped, judged, last_word)))
        ok = PRBoolH(data=arming.ok_pin(stopped, judged, last_word))
        ok.header.stamp = ok.init_time = ok.current_time = now
        self.ok_pub.publish(ok)
