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
The governor node: the reference in, an admissible reference out (governor/ does the work).

`input_profile: pr4dof` (a drop-in for the builders' sing_evader): ref_pose (PRArrayH, q) and
joint_position (PRArrayH, the encoders) in; ref_pose_mod (PRArrayH, the reference's stamp and
frame_id) and sing_pin (PRBoolH, true = the unmodified reference is safe) out.
`input_profile: ros2_control`: reference/commands (Float64MultiArray) and joint_states in;
commands out (a forward_command_controller's input), joint order from joint_names. Both:
governor/status (GovernorStatus). It follows the monitor's singularity/stop: unheard, silent
past its deadline, or true (start-up included), it holds where the robot is and rejoins at
bounded speed once released. A stale, missing or bad reference holds the last command and says
so; the output is republished while held, and offers a deadline so that the controller notices
a dead governor. docs/governor.md.
"""

from __future__ import annotations

import math
import typing

import numpy as np
from pr_msgs.msg import PRArrayH, PRBoolH
from pr_singularity_monitor_msgs.msg import GovernorStatus
from rclpy.clock import Clock, ClockType
from rclpy.event_handler import SubscriptionEventCallbacks
from rclpy.node import Node
from rclpy.parameter import Parameter
from sensor_msgs.msg import JointState
from std_msgs.msg import Bool, Float64MultiArray

from .episodes import EpisodeLog
from .parameters import declare_all, ParameterSpec
from .pr4dof_io import robot_from_params
from .qos import DEFAULT_STOP_RATE_HZ, RCLCPP_DEFAULT_QOS, stop_deadline_s, stop_qos, with_deadline
from .runner import run_node
from ..errors import ConfigError
from ..governor import GovernorConfig, GovernorOutput, make_governor, Mode
from ..importers.pr4dof_refs import poses_from_lengths, RefFileError
from ..kinematics import GeometryError, Robot
from ..monitoring.arithmetic import arithmetic, CORES, CoreUnavailable
from ..monitoring.decision import Limits, LimitsError
from ..monitoring.pose_input import stamp_seconds

NODE_NAME = 'singularity_governor'
PROFILES = ('pr4dof', 'ros2_control')
STATUS_TOPIC = 'governor/status'
STEP_TOLERANCE_S = 1e-6      # a modified step needs period_s of the steady clock, less this
DEFAULTS = GovernorConfig()

PARAMETERS = (
    ParameterSpec('input_profile', 'pr4dof',
                  "pr4dof (the builders' ref_pose / ref_pose_mod) or ros2_control "
                  '(reference/commands -> commands)'),
    ParameterSpec('joint_names', ['q13', 'q23', 'q33', 'q42'],
                  'ros2_control: the joint_states names of the actuators of limbs 1..4, matched '
                  "by name (as the monitor's joint_names)"),
    ParameterSpec('command_joints', Parameter.Type.STRING_ARRAY,
                  'ros2_control: the joints of reference/commands and commands in array order '
                  "(the forward_command_controller's joints), each one of joint_names; empty = "
                  'joint_names'),
    ParameterSpec('x_coord_topic', 'x_coord',
                  'pr4dof: the measured pose (PRArrayH x z theta psi, m and rad: their forward '
                  'kinematics of the encoders); fresh at the start, the assembly mode nearest it '
                  'is the one kept (else initial_pose); empty = not subscribed'),
    ParameterSpec('geometry_file', '', 'robot geometry YAML; empty = shipped Table 1 geometry'),
    ParameterSpec('robot_config_params', Parameter.Type.DOUBLE_ARRAY,
                  'pr4dof: their 11-vector (R1 R2 R3 ds beta_FB beta_FC Rm1 Rm2 Rm3 beta_MB '
                  'beta_MC, m and rad); wins over geometry_file'),
    ParameterSpec('initial_pose', [0.0, 0.70, 0.0, 0.0],
                  'x z theta psi (m, rad): the assembly mode nearest it is the one kept'),
    ParameterSpec('det_jd_limit', 0.015, "the monitor's |det_jd| limit (m^2)", 3e-4, 1.0),
    ParameterSpec('omega_limit_deg', 1.80, "the monitor's Omega limit (deg)", 0.5, 90.0),
    ParameterSpec('omega_limits_deg', Parameter.Type.DOUBLE_ARRAY,
                  "the monitor's per-pair Omega limits (12 13 14 23 24 34, deg; 0 = not judged)"),
    ParameterSpec('core', 'compiled', 'the governor step and its per-pose arithmetic: compiled '
                  '(C++, governor.hpp) or python (governor/core.py)'),
    ParameterSpec('max_speed_m_s', DEFAULTS.max_speed_m_s,
                  'largest actuator speed of a modified command (m/s)', 1e-4, 1.0),
    ParameterSpec('max_accel_m_s2', DEFAULTS.max_accel_m_s2,
                  'largest actuator acceleration of a modified command (m/s^2)', 1e-3, 100.0),
    ParameterSpec('period_s', DEFAULTS.period_s, "the reference's period (s)", 1e-3, 1.0),
    ParameterSpec('band', DEFAULTS.band, 'hysteresis in r before rejoining', 0.0, 1.0),
    ParameterSpec('margin_floor', DEFAULTS.margin_floor, 'least margin in r', 0.0, 1.0),
    ParameterSpec('k_noise', DEFAULTS.k_noise, 'mocap noise margin (standard deviations)',
                  0.1, 10.0),
    ParameterSpec('k_clearance', DEFAULTS.k_clearance,
                  'joint-play margin (standard deviations)', 0.1, 10.0),
    ParameterSpec('noise_m', DEFAULTS.noise_m, 'mocap noise, 1 sigma, x and z (m)', 0.0, 0.01),
    ParameterSpec('noise_deg', DEFAULTS.noise_deg, 'mocap noise, 1 sigma, angles (deg)',
                  0.0, 5.0),
    ParameterSpec('clearance_sigma_m', DEFAULTS.clearance_sigma_m,
                  'joint play, 1 sigma, actuator space (m)', 0.0, 0.01),
    ParameterSpec('stroke_margin_m', DEFAULTS.stroke_margin_m,
                  'the command stays this far inside the strokes (m)', 0.0, 0.1),
    ParameterSpec('reach_m', DEFAULTS.reach_m,
                  'farther than this from the reference, hold instead (m)', 1e-4, 1.0),
    ParameterSpec('max_sign_changes_per_s', DEFAULTS.max_sign_changes_per_s,
                  'per actuator, of the deviation', 1, 100),
    ParameterSpec('max_jump_m', DEFAULTS.max_jump_m,
                  'a reference that moves more than this in one sample is caught up with at '
                  'bounded speed, not followed (m)', 1e-4, 0.05),
    ParameterSpec('reference_timeout_s', 0.05,
                  'no reference for this long: hold and republish (s)', 1e-3, 10.0),
    ParameterSpec('max_reference_age_s', 0.0,
                  'a reference stamped older than this is stale (s); 0 = off (their RefPose '
                  'stamps with the node clock of another machine)', 0.0, 10.0),
    ParameterSpec('measurement_timeout_s', 0.1,
                  'encoders older than this are not used (s)', 1e-3, 10.0),
    ParameterSpec('stop_publish_rate_hz', DEFAULT_STOP_RATE_HZ,
                  "the monitor's: its stop topic's deadline is two periods", 0.1, 1000.0),
    ParameterSpec('require_monitor', True,
                  'hold while no monitor is heard (false only for a bench without one)'),
)


def governor_config(p: dict[str, typing.Any]) -> GovernorConfig:
    """Build the pure governor's configuration from the parameters (ConfigError if invalid)."""
    try:
        limits = Limits(p['det_jd_limit'], p['omega_limit_deg'],
                        omega_limits_deg=tuple(p['omega_limits_deg'] or ()))
        return GovernorConfig(
            limits=limits, max_speed_m_s=p['max_speed_m_s'], max_accel_m_s2=p['max_accel_m_s2'],
            period_s=p['period_s'], band=p['band'], margin_floor=p['margin_floor'],
            k_noise=p['k_noise'], k_clearance=p['k_clearance'], noise_m=p['noise_m'],
            noise_deg=p['noise_deg'], clearance_sigma_m=p['clearance_sigma_m'],
            stroke_margin_m=p['stroke_margin_m'], reach_m=p['reach_m'],
            max_sign_changes_per_s=int(p['max_sign_changes_per_s']),
            max_jump_m=p['max_jump_m'])
    except (LimitsError, ValueError, TypeError) as err:
        raise ConfigError(str(err)) from err


def four(values: typing.Sequence[float]) -> tuple | None:
    """Four finite floats, or None."""
    try:
        out = tuple(float(v) for v in values)
    except (TypeError, ValueError):
        return None
    return out if len(out) == 4 and all(map(math.isfinite, out)) else None


class GovernorNode(Node):
    """Reference in, admissible reference out; holds whenever it cannot judge."""

    def __init__(self, **kwargs: typing.Any) -> None:
        super().__init__(NODE_NAME, **kwargs)
        p = declare_all(self, PARAMETERS)
        if p['input_profile'] not in PROFILES:
            raise ConfigError(f"input_profile must be one of {', '.join(PROFILES)}, got "
                              f"{p['input_profile']!r}")
        if p['core'] not in CORES:
            raise ConfigError(f"core must be one of {', '.join(CORES)}, got {p['core']!r}")
        names = list(p['joint_names'])
        if len(names) != 4 or len(set(names)) != 4:
            raise ConfigError(f'joint_names needs 4 distinct names, got {names}')
        self.joint_names = names
        order = list(p['command_joints'] or names)
        if sorted(order) != sorted(names):
            raise ConfigError(f'command_joints must list each of joint_names {names} once, got '
                              f'{order}')
        self.cmd_index = [names.index(n) for n in order]   # array element k = actuator [k]
        try:
            robot = Robot.from_yaml(p['geometry_file']) if p['geometry_file'] else Robot.default()
            robot = robot_from_params(robot, p, self.get_logger())
            kin = arithmetic(p['core'], robot.single.base, robot.single.plat)
        except (GeometryError, CoreUnavailable) as err:
            raise ConfigError(str(err)) from err
        self.robot = robot
        self.initial_pose = [float(v) for v in p['initial_pose']]
        if len(self.initial_pose) != 4:
            raise ConfigError('initial_pose needs 4 values')
        g = robot.geometry
        self.governor = make_governor(kin, governor_config(p), g.q_min, g.q_max)
        self.p = p
        self.steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.episodes = EpisodeLog(self.get_logger())
        self.q_meas: tuple | None = None
        self.meas_at: float | None = None
        self.x_meas: tuple | None = None
        self.x_meas_at: float | None = None
        self.monitor_stop: bool | None = None        # None: never heard
        self.monitor_silent = False
        self.last_ref_at: float | None = None
        self.last_header: typing.Any = None
        self.last_out: GovernorOutput | None = None
        self.last_ref: tuple | None = None
        self.published = 0
        self.last_step_at: float | None = None
        deadline = 2.0 * p['reference_timeout_s']
        self.out_qos = with_deadline(RCLCPP_DEFAULT_QOS, deadline)
        self.status_pub = self.create_publisher(GovernorStatus, STATUS_TOPIC, 10)
        if p['input_profile'] == 'pr4dof':
            self.out_pub = self.create_publisher(PRArrayH, 'ref_pose_mod', self.out_qos)
            self.pin_pub = self.create_publisher(PRBoolH, 'sing_pin', self.out_qos)
            self.create_subscription(PRArrayH, 'ref_pose', self.on_pr4dof_reference,
                                     RCLCPP_DEFAULT_QOS)
            self.create_subscription(PRArrayH, 'joint_position',
                                     lambda m: self.on_measured(m.data), RCLCPP_DEFAULT_QOS)
            if p['x_coord_topic']:
                self.create_subscription(PRArrayH, p['x_coord_topic'],
                                         lambda m: self.on_measured_pose(m.data),
                                         RCLCPP_DEFAULT_QOS)
        else:
            self.out_pub = self.create_publisher(Float64MultiArray, 'commands', self.out_qos)
            self.pin_pub = None
            self.create_subscription(Float64MultiArray, 'reference/commands',
                                     self.on_array_reference, RCLCPP_DEFAULT_QOS)
            self.create_subscription(JointState, 'joint_states', self.on_joint_states,
                                     RCLCPP_DEFAULT_QOS)
        self.create_subscription(
            Bool, 'singularity/stop', self.on_monitor_stop,
            stop_qos(stop_deadline_s(p['stop_publish_rate_hz'])),
            event_callbacks=SubscriptionEventCallbacks(deadline=self.on_monitor_deadline))
        self.create_timer(p['reference_timeout_s'] / 2.0, self.on_timer)
        limits = self.governor.config.limits
        self.get_logger().info(
            f"governor ({p['input_profile']}): limits |det_jd| {limits.det_jd_limit}, Omega "
            f"{list(limits.pair_limits)} deg; max {p['max_speed_m_s']} m/s, "
            f"{p['max_accel_m_s2']} m/s^2; holds until the monitor releases its stop")

    # --- inputs ----------------------------------------------------------------------------

    def now(self) -> float:
        return self.steady.now().nanoseconds * 1e-9

    def on_measured(self, values: typing.Sequence[float]) -> None:
        q = four(values)
        self.episodes.set('measurement', q is None, 'bad encoder sample (not 4 finite values)')
        if q is not None:
            self.q_meas, self.meas_at = q, self.now()

    def on_measured_pose(self, values: typing.Sequence[float]) -> None:
        x = four(values)
        self.episodes.set('measured_pose', x is None, 'bad measured pose (not 4 finite values)')
        if x is not None:
            self.x_meas, self.x_meas_at = x, self.now()

    def on_joint_states(self, msg: JointState) -> None:
        named = dict(zip(msg.name, msg.position))
        self.on_measured([named.get(n, math.nan) for n in self.joint_names])

    def on_monitor_stop(self, msg: Bool) -> None:
        self.monitor_stop, self.monitor_silent = bool(msg.data), False

    def on_monitor_deadline(self, _event: typing.Any) -> None:
        self.monitor_silent = True

    def on_pr4dof_reference(self, msg: PRArrayH) -> None:
        self.reference(four(msg.data), msg.header)
        self.episodes.set('fault', False)

    def on_array_reference(self, msg: Float64MultiArray) -> None:
        q = four(msg.data)
        if q is not None:                          # command_joints order -> limbs 1..4
            limbs = [0.0] * 4
            for k, i in enumerate(self.cmd_index):
                limbs[i] = q[k]
            q = tuple(limbs)
        self.reference(q, None)

    # --- the rule --------------------------------------------------------------------------

    def hold_reason(self) -> str:
        """Why the governor must hold where the robot is ('' when the monitor allows motion)."""
        if not self.p['require_monitor']:
            return ''
        if self.monitor_stop is None:
            return 'no monitor heard on singularity/stop'
        if self.monitor_silent:
            return 'the monitor is silent (singularity/stop missed its deadline)'
        if self.monitor_stop:
            return 'the monitor holds a stop (or has not judged the robot yet)'
        return ''

    def measured(self, now: float) -> tuple | None:
        if self.meas_at is None or now - self.meas_at > self.p['measurement_timeout_s']:
            return None
        return self.q_meas

    def _start(self, q_ref: tuple, now: float) -> bool:
        """Start where the robot is (the encoders, else the first reference)."""
        q0 = self.measured(now) or q_ref
        fresh = self.x_meas_at is not None and \
            now - self.x_meas_at <= self.p['measurement_timeout_s']
        seed = list(self.x_meas) if fresh else self.initial_pose   # the robot's assembly mode
        try:
            pose = poses_from_lengths(self.robot, np.array([q0]), seed).poses[0]
        except RefFileError as err:
            self.episodes.set('start', True, f'cannot start: {err}')
            return False
        self.episodes.set('start', False)
        self.governor.start(q0, pose)
        return True

    def reference(self, q_ref: tuple | None, header: typing.Any) -> None:
        """One reference sample: step the governor and publish (bad input: hold and say so)."""
        now = self.now()
        bad = '' if q_ref is not None else 'bad reference (not 4 finite values)'
        if not bad and header is not None and self.p['max_reference_age_s'] > 0:
            age = self.get_clock().now().nanoseconds * 1e-9 - stamp_seconds(header.stamp)
            if age > self.p['max_reference_age_s']:
                bad = f'stale reference ({age:.3f} s old)'
        self.episodes.set('reference', bool(bad), bad)
        if bad:
            self.publish_held(bad, header)
            return
        if not self.governor.started:
            hold = self.hold_reason()
            if self.measured(now) is None and hold:
                # where the robot is is unknown: no command at all until the encoders or the
                # monitor's release say it (the output's deadline tells the controller)
                self.episodes.set('waiting', True, f'no command published: no encoder sample '
                                  f'and {hold}')
                self.publish_status_only(hold, q_ref, header)
                return
            self.episodes.set('waiting', False)
            if not self._start(q_ref, now):
                return
        self.last_ref_at, self.last_header, self.last_ref = now, header, q_ref
        period = self.p['period_s']
        if (self.last_out is not None and self.last_out.mode != Mode.FOLLOWING
                and self.last_step_at is not None
                and now - self.last_step_at < period - STEP_TOLERANCE_S):
            # references faster than period_s: at most one bounded step per period_s of the
            # steady clock while modifying, so that max_speed_m_s holds in time as well as per
            # sample (a reference 1 ms early waits for the next one)
            self.episodes.set('reference_rate', True, 'references arrive faster than period_s '
                              f'({now - self.last_step_at:.4f} s < {period} s): one step per '
                              'period_s while modifying')
            self.publish(self.last_out, q_ref, header)
            return
        self.last_step_at = now
        out = self.governor.step(q_ref, None, self.measured(now), self.hold_reason())
        if out.mode == Mode.FOLLOWING:
            self.episodes.set('reference_rate', False)
        self.publish(out, q_ref, header)

    def new_status(self, header: typing.Any) -> GovernorStatus:
        """Return a status with the reference's header, else stamped now."""
        status = GovernorStatus()
        if header is not None:
            status.header = header
        else:
            status.header.stamp = self.get_clock().now().to_msg()
        return status

    def publish_status_only(self, why: str, q_ref: tuple, header: typing.Any) -> None:
        """Publish a HOLDING status with no command (nothing is known of where the robot is)."""
        status = self.new_status(header)
        status.mode = int(Mode.HOLDING)
        status.reason = f'waiting for an encoder sample: {why}'
        status.deviation_m = status.r_reference = status.r_command = status.margin = math.nan
        status.reference_safe = False
        status.monitor_ok = False
        status.q_reference = [float(v) for v in q_ref]
        status.q_command = [math.nan] * 4
        self.status_pub.publish(status)

    def publish_held(self, why: str, header: typing.Any) -> None:
        """Republish the last command, HOLDING, with why (nothing before the first command)."""
        if self.last_out is None:
            return
        out = self.last_out._replace(mode=Mode.HOLDING, reason=why)
        self.publish(out, self.last_ref, header if header is not None else self.last_header)

    def on_timer(self, now: float | None = None) -> None:
        """Hold (republish) and say so when the reference is silent past reference_timeout_s."""
        now = self.now() if now is None else now
        silent = self.last_ref_at is not None and now - self.last_ref_at > \
            self.p['reference_timeout_s']
        self.episodes.set('reference_silent', silent, 'no reference for more than '
                          f"{self.p['reference_timeout_s']} s: holding the last command")
        if silent:
            self.publish_held(f'no reference for {now - self.last_ref_at:.3f} s', None)

    def on_callback_error(self, err: BaseException) -> None:
        """Say once that a callback failed and hold the last command; the node spins on."""
        self.episodes.set('fault', True, f'callback error, the last command is held: {err!r}',
                          error=True)
        self.publish_held(f'internal error: {err!r}', None)

    # --- outputs ---------------------------------------------------------------------------

    def publish(self, out: GovernorOutput, q_ref: tuple, header: typing.Any) -> None:
        self.last_out = out
        if self.pin_pub is not None:
            msg = PRArrayH()
            if header is not None:
                msg.header = header
            msg.init_time = msg.current_time = self.get_clock().now().to_msg()
            msg.data = [float(v) for v in out.q]
            self.out_pub.publish(msg)
            pin = PRBoolH()
            if header is not None:
                pin.header = header
            pin.init_time = pin.current_time = msg.current_time
            pin.data = bool(out.ref_safe)
            self.pin_pub.publish(pin)
        else:
            arr = Float64MultiArray()
            arr.data = [float(out.q[i]) for i in self.cmd_index]     # limbs -> array order
            self.out_pub.publish(arr)
        status = self.new_status(header)
        status.mode = int(out.mode)
        status.reason = out.reason
        status.deviation_m = float(out.deviation_m)
        status.r_reference = float(out.r_ref)
        status.r_command = float(out.r_cmd)
        status.margin = float(out.margin)
        status.reference_safe = bool(out.ref_safe)
        status.monitor_ok = not self.hold_reason()
        status.q_reference = [float(v) for v in q_ref] if q_ref else [math.nan] * 4
        status.q_command = [float(v) for v in out.q]
        self.status_pub.publish(status)
        self.published += 1
        self.episodes.set('mode', out.mode == Mode.HOLDING, f'HOLDING: {out.reason}')


def main(args: list[str] | None = None) -> int:
    """`ros2 run pr_singularity_monitor governor [--ros-args ...]`; exit 1 on bad configuration."""
    return run_node(NODE_NAME, GovernorNode, args,
                    guard=lambda node, err: node.on_callback_error(err))
