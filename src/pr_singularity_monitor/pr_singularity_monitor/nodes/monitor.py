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
The monitor node: mocap pose + joint states in, singularity status and latched stop flag out.

Callbacks only read message fields and call the pure state machine monitoring.core.MonitorCore;
this module is ROS plumbing: parameters, QoS, timers, services, the state file, /diagnostics.
"""

from __future__ import annotations

import math
import pathlib
import sys
import time
import typing

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import PoseStamped
from pr_singularity_monitor_msgs.msg import SingularityLimits, SingularityStatus
from rclpy.clock import Clock, ClockType
from rclpy.duration import Duration
from rclpy.event_handler import PublisherEventCallbacks, SubscriptionEventCallbacks
from rclpy.node import Node
from rclpy.parameter import Parameter
from sensor_msgs.msg import JointState
from std_msgs.msg import Bool, Float64
from std_srvs.srv import Trigger

from . import pr4dof_io, provenance
from .episodes import EpisodeLog
from .parameters import declare_all, ParameterSpec
from .qos import (DIAGNOSTICS_QOS, sensor_qos, SPEED_SCALE_QOS, STATUS_QOS, stop_deadline_s,
                  stop_qos)
from .runner import run_node
from ..errors import ConfigError
from ..kinematics import GeometryError, Robot
from ..monitoring import persist
from ..monitoring.approach import ApproachConfig
from ..monitoring.arithmetic import CoreUnavailable
from ..monitoring.config import CoreConfig, InputTolerances
from ..monitoring.core import MonitorCore, Status
from ..monitoring.decision import (DET_JD_LIMIT_FLOOR, Level, Limits, LimitsError,
                                   OMEGA_LIMIT_FLOOR_DEG, Reason, reason_text)
from ..monitoring.pose_input import InputError, stamp_seconds, Transform
from ..monitoring.stamps import StampPolicy

NODE_NAME = 'singularity_monitor'
IDENTITY = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0]

PARAMETERS = (
    ParameterSpec('input_profile', 'ros',
                  "ros: PoseStamped + JointState; pr4dof: the builders' pr_msgs topics in and "
                  'out (PRArrayH / PRMocap in, PROTS + PRFloatH + PRBoolH out; '
                  'docs/rehab-stack.md)'),
    ParameterSpec('pose_topic', 'mocap/platform/pose',
                  'geometry_msgs/PoseStamped of the tracked platform rigid body '
                  '(sensor-data QoS)'),
    ParameterSpec('joint_states_topic', 'joint_states',
                  'sensor_msgs/JointState with the actuator lengths (m), sensor-data QoS; other '
                  'joints in the same message are ignored'),
    ParameterSpec('joint_names', ['q13', 'q23', 'q33', 'q42'],
                  'JointState names of the actuators of limbs 1..4, matched by name'),
    ParameterSpec('pose_source', 'both',
                  'which pose is judged: both (mocap pose at every pose and encoder-tracked pose '
                  'at every joint state), mocap, or encoders (no motion capture)'),
    ParameterSpec('core', 'compiled',
                  'per-sample arithmetic: compiled (the C++ core pr_singularity_core; the node '
                  'refuses to start when it cannot be imported) or python (the reference); the '
                  'rules are the same Python code with either'),
    ParameterSpec('initial_pose', [0.0, 0.70, 0.0, 0.0],
                  'pose_source encoders: where the robot rests at start [x m, z m, theta rad, '
                  'psi rad]; the branch is seeded only when the encoders match it within the '
                  'branch tolerances and no other forward-kinematics solution is near'),
    ParameterSpec('max_actuator_speed_m_s', 0.5,
                  'a joint state whose step from the last accepted one is faster than this '
                  '(+1 mm) is a glitch: BAD_INPUT, and the tracked branch does not move (m/s)',
                  1e-3, 100.0),
    ParameterSpec('base_frame_id', 'base_link',
                  'frame_id of the robot base O_f in published status'),
    ParameterSpec('mocap_frame_id', '',
                  'required frame_id of incoming poses; empty accepts any frame'),
    ParameterSpec('mocap_to_base', IDENTITY,
                  'static transform of the mocap frame in the base frame [x y z (m) qx qy qz qw]'),
    ParameterSpec('body_to_platform', IDENTITY,
                  'transform from the tracked rigid body to O_m [x y z (m) qx qy qz qw]'),
    ParameterSpec('geometry_file', '', 'robot geometry YAML; empty = shipped Table 1 geometry'),
    ParameterSpec('det_jd_limit', 0.015, 'stop when |det_jd| is below this (m^2; a limit '
                  'belongs to one build: det_jd scales with the square of its size; at least '
                  'the noise floor DET_JD_LIMIT_FLOOR, docs/fail-safety.md)',
                  DET_JD_LIMIT_FLOOR, 0.999),
    ParameterSpec('omega_limit_deg', 1.80, 'stop when min Omega_ij is below this (deg; at least '
                  'the noise floor OMEGA_LIMIT_FLOOR_DEG, docs/fail-safety.md)',
                  OMEGA_LIMIT_FLOOR_DEG, 89.0),
    ParameterSpec('omega_limits_deg', Parameter.Type.DOUBLE_ARRAY,
                  'per-pair Omega limits (deg), six doubles for pairs 12 13 14 23 24 34; 0.0 = '
                  'that pair is not judged, else at least OMEGA_LIMIT_FLOOR_DEG; unset/empty = '
                  'omega_limit_deg for all six'),
    ParameterSpec('warn_margin', 0.2, 'WARN below (1 + margin) * limit (fraction); also the '
                  'speed_scale band', 0.0, 10.0),
    ParameterSpec('speed_scale_leaving_multiplier', 1.0,
                  'hysteresis of speed_scale when r rises again: it rises no faster than over a '
                  'band this many times warn_margin (MoveIt Servo uses 2); 1 = off', 1.0, 100.0),
    ParameterSpec('velocity_window_s', 0.1,
                  'time_to_limit_s: least-squares slope of r over this much of the newest '
                  'judged samples (s)', 1e-3, 10.0),
    ParameterSpec('prediction_horizon_s', 0.5,
                  'REASON_PREDICTED (WARN) while time_to_limit_s is below this (s)', 0.0, 60.0),
    ParameterSpec('assembly_mode', 0,
                  'expected sign of det_jd: +1 or -1, or 0 to learn it from the first valid pose',
                  -1, 1),
    ParameterSpec('y_offset_max_m', 0.01, 'reject poses with |y| of O_m above this (m)',
                  1e-6, 1.0),
    ParameterSpec('off_model_max_deg', 3.0,
                  'reject poses whose rotation leaves Ry*Rz by more than this (deg)', 1e-3, 90.0),
    ParameterSpec('ik_residual_max_m', 0.01,
                  'stop when max |q_IK(pose) - q_encoders| exceeds this (m)', 1e-6, 1.0),
    ParameterSpec('branch_tolerance_m', 0.02,
                  'stop (ASSEMBLY_MODE) when the measured O_m is further than this from the '
                  'encoder-tracked assembly branch (m)', 1e-4, 0.05),
    ParameterSpec('branch_tolerance_deg', 5.0,
                  'the same for the angles theta, psi (deg)', 1e-2, 15.0),
    ParameterSpec('pose_timeout_s', 0.05,
                  'stop when no pose was accepted for this long (s, steady clock)', 1e-3, 60.0),
    ParameterSpec('joint_state_timeout_s', 0.05,
                  'stop when no joint state was accepted for this long (s, steady clock)',
                  1e-3, 60.0),
    ParameterSpec('max_sample_age_s', 0.1,
                  'reject a sample older than this when judged (node clock - stamp, s); 0 '
                  'disables this check only, for hosts whose clocks are not synchronised',
                  0.0, 1.0),
    ParameterSpec('max_future_s', 0.1,
                  'reject input stamps later than now + this (s, node clock)', 0.0, 1.0),
    ParameterSpec('max_stamp_skew_s', 0.05,
                  'reject a pose more than this from its paired joint state, or lagging the '
                  'newest joint state by more (s)', 1e-4, 0.5),
    ParameterSpec('reset_window_s', 0.2,
                  'a reset needs every required input accepted, fresh and safe for this long '
                  '(s), and hold at least three clean samples of each (two input periods); '
                  'at least twice '
                  'watchdog_period_s', 1e-3, 60.0),
    ParameterSpec('state_file', '',
                  'latch state file; empty = $ROS_HOME/pr_singularity_monitor/<namespace>/'
                  '<node name>.json (ROS_HOME defaults to ~/.ros)'),
    ParameterSpec('watchdog_period_s', 0.01,
                  'steady-clock watchdog period (s); at most half the smallest input timeout',
                  1e-4, 10.0),
    ParameterSpec('stop_publish_rate_hz', 20.0,
                  'rate at which /singularity/stop is republished (Hz); the topic offers a DDS '
                  'deadline of twice its period (0.1 s at the default)',
                  1.0, 1000.0),
    ParameterSpec('diagnostics_period_s', 1.0, 'period of /diagnostics messages (s)', 0.01, 60.0),
    ParameterSpec('calibration_source', '',
                  'provenance of the limits (written by the calibrate tool), logged at start'),
    ParameterSpec('sensor_qos_depth', 1,
                  'history depth of the pose and joint-state subscriptions: 1 judges always the '
                  'newest sample (a backlog is dropped by the middleware and counted as lost); '
                  'deeper with sensor_qos_reliable judges every sample (replays, CI)', 1, 10000),
    ParameterSpec('sensor_qos_reliable', False,
                  'subscribe to the inputs with reliable QoS instead of best effort (lossless '
                  'replays, e.g. in CI); the publishers must then be reliable too'),
) + pr4dof_io.PARAMETERS
INPUT_PROFILES = ('ros', 'pr4dof')

# Relative names: in the root namespace /singularity/status etc.; `-r __ns:=/robot1` moves them
# (and the dashboard's and recorder's) to /robot1/singularity/status.
STATUS_TOPIC = 'singularity/status'
STOP_TOPIC = 'singularity/stop'
SPEED_SCALE_TOPIC = 'singularity/speed_scale'
RESET_SERVICE = 'singularity/reset'
ACCEPT_ASSEMBLY_MODE_SERVICE = 'singularity/accept_assembly_mode'
DIAGNOSTICS_TOPIC = '/diagnostics'
"""Absolute, as diagnostic_updater publishes it: the standard aggregator listens there, whatever
the namespace; each status's name carries the node's fully qualified name."""
DIAGNOSTIC_SUFFIX = ': Type II singularity'
"""The status name is the node's fully qualified name + this: two monitors never collide."""


def in_namespace(status_name: str, namespace: str) -> bool:
    """
    Tell whether a /diagnostics status ('<fully qualified node>: ...') is of a node in namespace.

    Directly in it, not below: a namespaced dashboard or recorder reads its own monitor only.
    """
    node = status_name.split(':', 1)[0]
    prefix = namespace.rstrip('/') + '/'
    return node.startswith(prefix) and '/' not in node[len(prefix):]


LIMIT_PARAMETERS = ('det_jd_limit', 'omega_limit_deg', 'warn_margin', 'calibration_source')


def core_config(p: dict[str, typing.Any]) -> CoreConfig:
    """Build the pure core's configuration from the declared parameters; ConfigError if invalid."""
    if p['input_profile'] not in INPUT_PROFILES:
        raise ConfigError(f"input_profile must be one of {', '.join(INPUT_PROFILES)}, got "
                          f"{p['input_profile']!r}")
    pr4dof_sync = p['input_profile'] == 'pr4dof' and p['pr4dof_pose_input'] == 'sync'
    pr4dof_io.check(p)
    check_together(p)
    try:
        return CoreConfig(
            limits=Limits(p['det_jd_limit'], p['omega_limit_deg'], p['warn_margin'],
                          tuple(p['omega_limits_deg'] or ())),
            tolerances=InputTolerances(p['y_offset_max_m'], p['off_model_max_deg'],
                                       p['ik_residual_max_m']),
            stamps=StampPolicy(p['max_future_s'], p['max_stamp_skew_s'], p['max_sample_age_s']),
            pose_timeout_s=p['pose_timeout_s'], joint_timeout_s=p['joint_state_timeout_s'],
            reset_window_s=p['reset_window_s'], pose_source=p['pose_source'],
            joint_names=tuple(p['joint_names']), mocap_frame_id=p['mocap_frame_id'],
            mocap_to_base=Transform.from_xyz_quat(p['mocap_to_base']),
            body_to_platform=Transform.from_xyz_quat(p['body_to_platform']),
            branch_tolerance_m=p['branch_tolerance_m'],
            branch_tolerance_deg=p['branch_tolerance_deg'],
            initial_pose=tuple(float(v) for v in p['initial_pose']),
            assembly_mode=int(p['assembly_mode']),
            approach=ApproachConfig(p['speed_scale_leaving_multiplier'], p['velocity_window_s'],
                                    p['prediction_horizon_s']),
            max_repeated_poses=int(p['max_repeated_poses']) if pr4dof_sync else 0,
            max_actuator_speed_m_s=p['max_actuator_speed_m_s'], core=p['core'])
    except (LimitsError, InputError, ValueError, TypeError) as err:
        raise ConfigError(str(err)) from err


def check_together(p: dict[str, typing.Any]) -> None:
    """Parameters that are valid one by one but not together; ConfigError naming both."""
    timeouts = {'pose_timeout_s': p['pose_timeout_s'],
                'joint_state_timeout_s': p['joint_state_timeout_s']}
    if p['pose_source'] == 'encoders':
        del timeouts['pose_timeout_s']
    short = min(timeouts, key=timeouts.get)
    if p['watchdog_period_s'] > 0.5 * timeouts[short]:
        raise ConfigError(f"watchdog_period_s {p['watchdog_period_s']} must be at most half of "
                          f'{short} {timeouts[short]}: a silent input would be seen up to a '
                          'watchdog period late')
    if p['reset_window_s'] < 2.0 * p['watchdog_period_s']:
        raise ConfigError(f"reset_window_s {p['reset_window_s']} must be at least twice "
                          f"watchdog_period_s {p['watchdog_period_s']}: the watchdog must be able "
                          'to see a silent input inside the window')


def fill_status(out: SingularityStatus, s: Status, stamp: typing.Any, mode_sign: int) -> None:
    """
    Copy one Status into a reused SingularityStatus (its frame id and limits set once).

    Fixed-size arrays are numpy arrays in rclpy messages: they are filled in place (the setters
    would validate and convert every element on each sample).
    """
    out.header.stamp = stamp
    out.source = s.source
    out.det_jd, out.det_jd_raw = s.det_jd, s.det_jd_raw
    out.omega_deg[:] = s.omega_deg
    out.dominant_pair[:] = s.dominant_pair
    out.omega_min_deg, out.linear_gap = s.omega_min_deg, s.linear_gap
    out.pose[:], out.q[:], out.ik_residual = s.pose, s.q, s.ik_residual
    out.encoder_pose[:] = s.encoder_pose
    out.encoder_det_jd, out.encoder_omega_min_deg = s.encoder_det_jd, s.encoder_omega_min_deg
    out.age = s.age_s
    out.level, out.stop, out.reason, out.latched_reason = (s.level, s.stop, s.reason,
                                                           s.latched_reason)
    out.reason_text = s.reason_text
    out.speed_scale, out.time_to_limit_s = s.speed_scale, s.time_to_limit_s
    out.escape_q[:] = s.escape_q
    out.limits.assembly_mode_sign = mode_sign


class MonitorNode(Node):
    """Publishes one SingularityStatus per judged sample and the latched stop flag."""

    def __init__(self, **kwargs: typing.Any) -> None:
        ros_argv = kwargs.pop('ros_argv', None)
        in_process = {o.name for o in kwargs.get('parameter_overrides') or ()}
        super().__init__(NODE_NAME, **kwargs)
        p = declare_all(self, PARAMETERS)
        self.limit_sources = provenance.parameter_sources(
            LIMIT_PARAMETERS, self.get_fully_qualified_name(), self.get_name(),
            set(getattr(self, '_parameter_overrides', {})), ros_argv, in_process)
        self.params_files = provenance.params_files(ros_argv)
        for path, keys in provenance.unmatched_files(ros_argv, self.get_fully_qualified_name()):
            self.get_logger().warning(
                f'params file {path} has no section for {self.get_fully_qualified_name()} '
                f"(its keys: {', '.join(keys)}): none of its values apply; key it '/**:'")
        self.calibration_source = p['calibration_source']
        try:
            robot = Robot.from_yaml(p['geometry_file']) if p['geometry_file'] else Robot.default()
            robot = pr4dof_io.robot_from_params(robot, p, self.get_logger())
        except GeometryError as err:
            raise ConfigError(str(err)) from err
        try:
            self.core = MonitorCore(robot, core_config(p))
        except CoreUnavailable as err:
            raise ConfigError(str(err)) from err
        self.limits = self.core.config.limits
        self.base_frame_id = p['base_frame_id']
        self.episodes = EpisodeLog(self.get_logger())
        self.state_path = persist.resolve(pathlib.Path(p['state_file']) if p['state_file']
                                          else persist.default_path(
                                              self.get_fully_qualified_name()))
        self.state_lock = persist.StateLock(self.state_path)
        self._take_state_lock()
        try:
            self._setup(p)
        except BaseException:
            self.state_lock.release()       # a refused start leaves the latch to the next one
            raise

    def _setup(self, p: dict[str, typing.Any]) -> None:
        """Build the rest of the node, once it owns its state file."""
        self._written = persist.Written(self.state_path)
        self._restore_state()
        self._save_state(self.core.state())     # ours from now on: watched, and writable?
        if self._lock_problem:
            self.core.persist_error = self._lock_problem
            self.core.hold_latched(self._lock_problem)
        elif self.core.persist_error and not self.core.latch.armed:
            # a file that cannot be written may be one that could not be read either (deleted
            # while latched, then the folder made read-only): the start-up stop may hide a real
            # one, so it is held as latched; resets stay refused until the file can be written
            self.core.hold_latched('the state file cannot be written at start, so a stop '
                                   'latched before this start cannot be ruled out')
        self.core.on_state_change = self._save_state
        self.core.on_stop_change = lambda _stopped: self.publish_stop()
        self.core.on_problem = self.episodes.set
        self.publishers_seen = {'pose': False, 'joint state': False}
        self._status_msg = SingularityStatus()
        self._status_msg.header.frame_id = self.base_frame_id
        self._status_msg.limits = self._limits_msg()
        self._diag_counts = self._counts()
        self._diag_time = time.monotonic()

        steady = Clock(clock_type=ClockType.STEADY_TIME)
        input_qos = sensor_qos(p['sensor_qos_depth'], reliable=p['sensor_qos_reliable'])
        self.status_pub = self.create_publisher(SingularityStatus, STATUS_TOPIC, STATUS_QOS)
        # a subscriber that joins hears the flag at once, not at the next republish: a
        # generator started while a stop is latched must never run until then
        matched = PublisherEventCallbacks(matched=self.on_stop_matched)
        self.stop_pub = self.create_publisher(
            Bool, STOP_TOPIC, stop_qos(stop_deadline_s(p['stop_publish_rate_hz'])),
            event_callbacks=matched)
        self.speed_pub = self.create_publisher(Float64, SPEED_SCALE_TOPIC, SPEED_SCALE_QOS)
        self._speed_msg = Float64()
        self.diag_pub = self.create_publisher(DiagnosticArray, DIAGNOSTICS_TOPIC, DIAGNOSTICS_QOS)
        self.lost = {'pose': 0, 'joint state': 0}
        pose_events = SubscriptionEventCallbacks(incompatible_qos=self.on_incompatible_qos,
                                                 message_lost=lambda e: self._lost('pose', e))
        joint_events = SubscriptionEventCallbacks(
            incompatible_qos=self.on_incompatible_qos,
            message_lost=lambda e: self._lost('joint state', e))
        self.pose_sub = self.pr4dof = None
        if p['input_profile'] == 'pr4dof':
            self.pr4dof = pr4dof_io.Pr4dofIo(
                self, self.core, p, self._publish_status,
                lambda: self._node_now(), lambda: self._steady_now(),  # noqa: E731 (tests swap)
                pose_events, joint_events, matched)
            self.pose_sub, self.joint_sub = self.pr4dof.pose_sub, self.pr4dof.joint_sub
            inputs = self.pr4dof.inputs
        else:
            if self.core.config.pose_source != 'encoders':
                self.pose_sub = self.create_subscription(PoseStamped, p['pose_topic'],
                                                         self.on_pose, input_qos,
                                                         event_callbacks=pose_events)
            self.joint_sub = self.create_subscription(JointState, p['joint_states_topic'],
                                                      self.on_joint_state, input_qos,
                                                      event_callbacks=joint_events)
            inputs = (p['joint_states_topic'] if self.pose_sub is None
                      else f"{p['pose_topic']} + {p['joint_states_topic']}")
        self.create_service(Trigger, RESET_SERVICE, self.on_reset)
        self.create_service(Trigger, ACCEPT_ASSEMBLY_MODE_SERVICE, self.on_accept_assembly_mode)
        self.create_timer(p['watchdog_period_s'], self.on_watchdog, clock=steady)
        self.create_timer(1.0 / p['stop_publish_rate_hz'], self.publish_stop, clock=steady)
        self.create_timer(p['diagnostics_period_s'], self.publish_diagnostics, clock=steady)
        self.publish_stop()
        self.get_logger().info(
            f"monitoring {inputs} ({p['input_profile']} profile, "
            f"pose_source {p['pose_source']}, joints "
            f"{', '.join(p['joint_names'])}); limits |det_jd| {self.limits.det_jd_limit}, "
            f'Omega {self.limits.omega_limit_deg} deg '
            f"(det_jd_limit from {self.limit_sources['det_jd_limit']}, omega_limit_deg from "
            f"{self.limit_sources['omega_limit_deg']}); state file {self.state_path}; "
            f'core {self.core.arith.name}')
        if self.limits.unjudged_pairs:
            self.get_logger().warning(
                f'per-pair Omega limits {list(self.limits.pair_limits)} deg (pairs 12 13 14 23 '
                f"24 34): pair(s) {', '.join(self.limits.unjudged_pairs)} NOT judged; only "
                'det_jd and the other pairs can stop there')
        self.get_logger().info(self._limits_provenance())

    # --- clocks (one place, so that tests can drive them) -------------------------------

    def _node_now(self) -> float:
        """
        Node clock (s): what input stamps are judged against (/clock under use_sim_time).

        Without sim time the ROS clock is the system clock: read it directly (rclpy's Time
        objects cost several microseconds per sample).
        """
        clock = self.get_clock()
        if clock.ros_time_is_active:
            return clock.now().nanoseconds * 1e-9
        return time.time()

    def _steady_now(self) -> float:
        """Monotonic clock (s): receipt times, timeouts, the reset window."""
        return time.monotonic()

    # --- callbacks ----------------------------------------------------------------------

    def on_joint_state(self, msg: JointState) -> None:
        try:
            st = msg.header.stamp
            status = self.core.on_joint_state(msg.name, msg.position, stamp_seconds(st),
                                              self._node_now(), self._steady_now())
            if status is not None:
                self._publish_status(status, st)
        except Exception as err:  # noqa: BLE001 -- never crash on input: a latched stop
            self.on_callback_error(err, 'joint state')

    def on_pose(self, msg: PoseStamped) -> None:
        try:
            st, pos, ori = msg.header.stamp, msg.pose.position, msg.pose.orientation
            status = self.core.on_pose(msg.header.frame_id, stamp_seconds(st),
                                       (pos.x, pos.y, pos.z), (ori.x, ori.y, ori.z, ori.w),
                                       self._node_now(), self._steady_now())
            if status is not None:
                self._publish_status(status, st)
        except Exception as err:  # noqa: BLE001 -- never crash on input: a latched stop
            self.on_callback_error(err, 'pose')

    def on_callback_error(self, err: BaseException, where: str = 'a callback') -> None:
        """
        Handle any exception while handling input, a timer or a service.

        The sample or event is unjudged, so a latched BAD_INPUT stop; logged once per kind,
        and the node runs on.
        """
        try:
            self.core.fault()                      # first: nothing below may keep it from us
        finally:
            self.publish_stop(force=True)
        try:
            self.episodes.set(f'callback_error:{where}', True,
                              f'STOP: {type(err).__name__} in {where}: {err}; stop latched '
                              '(BAD_INPUT)', error=True)
        except Exception:  # noqa: BLE001 -- the stop is latched and published already
            pass

    def last_word(self) -> None:
        """
        Send stop True to every subscriber on the way out.

        On the way out: a signal, an exception out of the executor, a normal end. It waits
        briefly for reliable delivery. A restart starts from the state file; a subscriber
        asking for the stop topic's deadline is told of a silence.
        """
        msg = Bool(data=True)
        self.stop_pub.publish(msg)
        pubs = [self.stop_pub]
        if self.pr4dof is not None:
            self.pr4dof.publish_stop(True, last_word=True)
            pubs += [self.pr4dof.stop_pub, self.pr4dof.external_pub, self.pr4dof.ok_pub]
        deadline = time.monotonic() + 0.5                 # one budget for all of them
        for pub in pubs:
            pub.wait_for_all_acked(Duration(seconds=max(deadline - time.monotonic(), 0.0)))
        self.get_logger().info('shutting down: published stop True as the last word')

    def on_watchdog(self) -> None:
        self._watch_state_file()
        lost = []
        for key, sub in (('pose', self.pose_sub), ('joint state', self.joint_sub)):
            if sub is None:
                continue
            if sub.get_publisher_count() > 0:
                self.publishers_seen[key] = True
            elif self.publishers_seen[key]:
                lost.append(f'{key} publisher gone')
        self.core.tick(self._steady_now(), lost)

    def on_stop_matched(self, info: typing.Any) -> None:
        """Tell a subscriber that joined a stop-carrying topic the flag now."""
        if info.current_count_change > 0:
            self.publish_stop()

    def _lost(self, stream: str, event: typing.Any) -> None:
        """
        Count, for /diagnostics, samples the middleware dropped before the callback.

        They come from a backlog under the newest-sample policy, or losses on the network.
        """
        self.lost[stream] += int(event.total_count_change)

    def on_incompatible_qos(self, event: typing.Any) -> None:
        """
        Handle a publisher on an input topic whose QoS cannot match.

        Its data will never arrive.
        """
        self.episodes.set('incompatible_qos', True,
                          f'an input publisher has incompatible QoS (policy '
                          f'{event.last_policy_kind}); its data cannot be received')

    def on_reset(self, _request: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        try:
            if self.core.persist_error:
                self._save_state(self.core.state())        # the disk may have recovered
            response.success, response.message = self.core.reset(self._steady_now())
            self.get_logger().info(
                f'reset requested: {response.message} ({self._reset_callers()})')
            self.publish_stop()
        except Exception as err:  # noqa: BLE001 -- a fault answers the caller and latches
            self.on_callback_error(err, 'the reset service')
            response.success, response.message = False, f'reset refused: internal error: {err}'
        return response

    def _reset_callers(self) -> str:
        """
        Who may have called the reset, as far as the graph tells.

        rclpy hands a service callback no caller identity (the request header's writer GUID is
        not passed on), and the ROS graph is unauthenticated: the best honest answer is the
        nodes that hold a client of the service now (a caller that has already left is not
        among them).
        """
        try:
            if self.count_clients(RESET_SERVICE) == 0:
                return 'caller unknown: no client of the service is visible in the graph'
            holders = []
            resolved = self.resolve_service_name(RESET_SERVICE)     # the graph's names are full
            for name, namespace in self.get_node_names_and_namespaces()[:64]:
                services = self.get_client_names_and_types_by_node(name, namespace)
                if any(service == resolved for service, _ in services):
                    holders.append(f"{namespace.rstrip('/')}/{name}")
            return ('caller not identified by ROS 2; nodes with a client of the service: '
                    f"{', '.join(holders) or 'none visible'}")
        except Exception as err:  # noqa: BLE001 - a graph query must never fail a reset
            return f'caller unknown (graph query failed: {err})'

    def on_accept_assembly_mode(self, _request: Trigger.Request,
                                response: Trigger.Response) -> Trigger.Response:
        try:
            response.success, response.message = self.core.accept_assembly_mode(
                self._steady_now())
            self.get_logger().info(f'accept_assembly_mode requested: {response.message}')
        except Exception as err:  # noqa: BLE001 -- a fault answers the caller and latches
            self.on_callback_error(err, 'the accept_assembly_mode service')
            response.success, response.message = False, f'refused: internal error: {err}'
        return response

    # --- state file ---------------------------------------------------------------------

    def _restore_state(self) -> None:
        saved, error = persist.load(self.state_path)
        self.core.restore(saved, error)
        if error:
            self.get_logger().error(f'{error}: the stop is held as latched until a reset')
        elif self.core.latch.stopped and self.core.latch.latched & Reason.LATCHED:
            self.get_logger().warning(
                f'stop latched by a previous run ({reason_text(self.core.latch.latched)}, '
                f'{self.state_path}): held until a reset')

    def _take_state_lock(self) -> None:
        """Own the state file (one latch, one monitor) or refuse to start naming the owner."""
        self._lock_problem = ''
        try:
            self.state_lock.acquire(self.get_fully_qualified_name())
        except persist.StateFileInUse as err:
            raise ConfigError(str(err)) from err
        except OSError as err:
            # no lock, no owner: held as a latched stop with resets refused (sticky), even if
            # the state file itself can be written (a directory planted at the lock's path)
            self._lock_problem = (f'cannot lock the state file ({self.state_lock.path}: {err}): '
                                  'another monitor could share the latch')
            self.get_logger().error(self._lock_problem)

    def _watch_state_file(self) -> None:
        """Notice a state file deleted, replaced or altered by anyone else; write ours again."""
        lost = self.state_lock.held()
        if lost:
            # another process owns the latch's file now: this monitor's latch is not one owner's
            self._lock_problem = f'state file {self.state_path}: {lost}'
            self.core.persist_error = self._lock_problem
            self.episodes.set('state_lock', True, f'{self.core.persist_error}; stop latched, '
                              'resets refused', error=True)
            self.core.fault()
        change = self._written.changed()
        if not change:
            return
        self.episodes.set('state_file_tampered', True,
                          f'state file {self.state_path} was {change} by someone else: writing '
                          "this monitor's state again (stop "
                          f'{self.core.latch.stopped})', error=True)
        self._save_state(self.core.state())
        self.episodes.set('state_file_tampered', False)

    def destroy_node(self) -> None:
        """Destroy the node and hand its state file on (the lock goes with the process too)."""
        try:
            super().destroy_node()
        finally:
            lock = getattr(self, 'state_lock', None)     # None: refused before it was made
            if lock is not None:
                lock.release()

    def _save_state(self, state: persist.LatchState) -> None:
        try:
            self._written.record(persist.save(self.state_path, state))
            self.core.persist_error = self._lock_problem      # sticky: another owns the lock
            self.episodes.set('state_file', False)
        except OSError as err:
            self.core.persist_error = f'cannot write the state file {self.state_path}: {err}'
            self.episodes.set('state_file', True,
                              f'{self.core.persist_error}; a restart would not see the current '
                              'stop, so resets are refused until it can be written', error=True)

    # --- publishing ---------------------------------------------------------------------

    def publish_stop(self, force: bool = False) -> None:
        """
        Publish the flag; with force, True whatever the core says.

        With force, the core's state may be the fault.
        """
        stopped = True if force else self.core.latch.stopped
        self.stop_pub.publish(Bool(data=stopped))
        if self.pr4dof is not None:
            self.pr4dof.publish_stop(stopped)

    def _publish_status(self, s: Status, stamp: typing.Any) -> None:
        fill_status(self._status_msg, s, stamp, self.core.mode_sign)
        self.status_pub.publish(self._status_msg)   # reused: publish() serialises at once
        self._speed_msg.data = s.speed_scale
        self.speed_pub.publish(self._speed_msg)

    def _limits_msg(self) -> SingularityLimits:
        return SingularityLimits(det_jd_limit=self.limits.det_jd_limit,
                                 omega_limit_deg=self.limits.omega_limit_deg,
                                 omega_limits_deg=list(self.limits.pair_limits),
                                 warn_margin=self.limits.warn_margin,
                                 assembly_mode_sign=self.core.mode_sign)

    def _limits_provenance(self) -> str:
        """One line: each limit, its value and where it came from (logged at start)."""
        lim, src = self.limits, self.limit_sources
        return (f'limits of {self.get_fully_qualified_name()}: det_jd_limit {lim.det_jd_limit} '
                f"[{src['det_jd_limit']}], omega_limit_deg {lim.omega_limit_deg} "
                f"[{src['omega_limit_deg']}], warn_margin {lim.warn_margin} "
                f"[{src['warn_margin']}]; calibration_source "
                f"{self.calibration_source or 'none'} [{src['calibration_source']}]; params "
                f"files: {', '.join(self.params_files) or 'none'}")

    def _counts(self) -> dict[str, int]:
        c = self.core
        return {'poses': c.pose.received, 'joint_states': c.joints.received,
                'rejected': c.pose.rejected + c.joints.rejected}

    def publish_diagnostics(self) -> None:
        now = time.monotonic()
        dt = max(now - self._diag_time, 1e-9)
        counts = self._counts()
        rates = {k: (counts[k] - self._diag_counts[k]) / dt for k in counts}
        self._diag_counts, self._diag_time = counts, now
        core, latch = self.core, self.core.latch
        status = DiagnosticStatus(name=self.get_fully_qualified_name() + DIAGNOSTIC_SUFFIX,
                                  hardware_id='3UPS+RPU')
        if core.persist_error:
            status.level, status.message = DiagnosticStatus.ERROR, core.persist_error
        elif latch.stopped and latch.latched == Reason.NO_DATA and not latch.armed:
            status.level, status.message = DiagnosticStatus.ERROR, 'no data'
        elif core.stale:
            status.level, status.message = DiagnosticStatus.STALE, 'stale input'
        elif latch.stopped:
            status.level = DiagnosticStatus.ERROR
            status.message = f'stop latched: {reason_text(latch.latched)}'
            if core.latch_note:
                status.message += f' ({core.latch_note})'
        elif core.last_level == Level.WARN:
            status.level, status.message = DiagnosticStatus.WARN, 'near the singularity limits'
        elif self.limits.unjudged_pairs:
            status.level = DiagnosticStatus.WARN
            status.message = (f"ok; Omega pair(s) {', '.join(self.limits.unjudged_pairs)} not "
                              'judged (omega_limits_deg)')
        else:
            status.level, status.message = DiagnosticStatus.OK, 'ok'
        steady = self._steady_now()
        values = {
            'stop': str(latch.stopped),
            'latched_reason': reason_text(latch.latched),
            'pose_source': core.config.pose_source,
            'pose_rate_hz': f"{rates['poses']:.1f}",
            'joint_state_rate_hz': f"{rates['joint_states']:.1f}",
            'pose_since_accepted_s': _since(steady, core.pose.last_rx),
            'joint_state_since_accepted_s': _since(steady, core.joints.last_rx),
            'pose_sample_age_s': _fmt(core.pose.last_age),
            'joint_state_sample_age_s': _fmt(core.joints.last_age),
            'poses_received_total': str(counts['poses']),
            'joint_states_received_total': str(counts['joint_states']),
            'poses_lost_total': str(self.lost['pose']),
            'joint_states_lost_total': str(self.lost['joint state']),
            'rejected_total': str(counts['rejected']),
            'rejected_for_age_pose': str(core.pose.rejected_age),
            'rejected_for_age_joint_state': str(core.joints.rejected_age),
            'det_jd_limit': str(self.limits.det_jd_limit),
            'omega_limit_deg': str(self.limits.omega_limit_deg),
            'omega_limits_deg': ' '.join(f'{v:g}' for v in self.limits.pair_limits),
            'unjudged_pairs': ' '.join(self.limits.unjudged_pairs) or 'none',
            'warn_margin': str(self.limits.warn_margin),
            **{f'{name}_from': source for name, source in self.limit_sources.items()},
            'params_files': ', '.join(self.params_files) or 'none',
            'calibration_source': self.calibration_source or 'none',
            'assembly_mode_sign': str(core.mode_sign),
            'state_file': str(self.state_path),
        }
        if core.last_indices is not None:
            ind = core.last_indices
            values.update(det_jd=f'{ind.det_jd:.5f}', omega_min_deg=f'{ind.omega_min_deg:.3f}',
                          dominant_pair='{}{}'.format(*ind.dominant_pair))
        status.values = [KeyValue(key=k, value=v) for k, v in values.items()]
        array = DiagnosticArray(status=[status])
        array.header.stamp = self.get_clock().now().to_msg()
        self.diag_pub.publish(array)


def _since(now: float, then: float | None) -> str:
    return 'never' if then is None else f'{now - then:.3f}'


def _fmt(value: float) -> str:
    return 'never' if math.isnan(value) else f'{value:.3f}'


def main(args: list[str] | None = None) -> int:
    """`ros2 run pr_singularity_monitor monitor [--ros-args ...]`; exit 1 on bad configuration."""
    argv = sys.argv if args is None else args        # what rclpy.init parses
    return run_node(NODE_NAME, lambda: MonitorNode(ros_argv=argv), args,
                    guard=lambda node, err: node.on_callback_error(err, 'the executor'),
                    last_word=lambda node: node.last_word())
