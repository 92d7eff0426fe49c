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
A model of the physical robot that turns a reference trajectory into "measured" data.

SYNTHETIC: this is our model, not the real robot. What it models (paper secs. 4.1-4.4):
- the controller: reference poses (0.1 s) -> IK -> actuator references interpolated to the
  10 ms controller period; each actuator tracks its reference as a first-order lag;
- the platform: the pose that satisfies the actuators' lengths, found by Newton from the
  previous pose (the robot stays on its assembly branch);
- joint clearance: a slowly varying actuator-space play (Ornstein-Uhlenbeck) mapped to the pose
  through dX/dq = (dq/dX)^-1, so it grows as the robot nears a singularity, saturating at the
  paper's measured 2 mm and 2.5 deg;
- loss of control below hidden true thresholds of |det_jd| or Omega_min at the physical pose:
  the platform then drifts along its least-constrained direction (as under an external force)
  and the operator stops the trajectory 0.5 s later, which cuts the recording;
- OptiTrack at 120 Hz (0.5 mm, 0.05 deg noise) and encoders at 100 Hz (1 um resolution).
Seeded and deterministic.
"""

from __future__ import annotations

import dataclasses
import math
import typing

import numpy as np

from .trajectories import SAMPLE_PERIOD_S
from ..kinematics import Robot

CONTROL_PERIOD_S = 0.01
MOCAP_PERIOD_S = 1.0 / 120.0
ENCODER_PERIOD_S = 0.01


@dataclasses.dataclass(frozen=True)
class PhysicalModel:
    """Parameters of the simulated robot. The loss thresholds are the hidden ground truth."""

    actuator_time_constant_s: float = 0.03
    clearance_sigma_m: float = 2.0e-4        # actuator-space play, stationary std (m)
    clearance_time_constant_s: float = 1.0
    clearance_max_position_m: float = 0.002  # paper sec. 4.2: 2 mm measured, actuators locked
    clearance_max_angle_deg: float = 2.5     # paper sec. 4.2: 2.5 deg
    loss_det_jd: float = 0.0135              # hidden: control is lost below this |det_jd| ...
    loss_omega_deg: float = 1.0              # ... or below this Omega_min (AC points, sec. 4.4)
    # after the loss: m/s (and rad/s) along the free direction
    drift_speed: float = 0.05
    # the operator stops the trajectory this long after the loss
    stop_delay_s: float = 0.5
    hold_end_s: float = 1.0                  # the platform is held at the end pose this long
    mocap_noise_m: float = 2.5e-4            # 1 sigma; "0.5 mm accuracy"
    mocap_noise_deg: float = 0.05
    encoder_resolution_m: float = 1e-6


class Execution(typing.NamedTuple):
    """Ground truth of one simulated execution."""

    completed: bool
    loss_time_s: float | None      # time control was lost (s from start)
    # 0.1 s reference sample at the loss (Table 5 "stops at sample N")
    loss_sample: int | None
    loss_cause: str | None         # "det_jd" or "omega"
    stop_time_s: float             # end of the recording


class Simulated(typing.NamedTuple):
    """Time series of one execution (times in s from the start)."""

    t_ref: np.ndarray
    x_ref: np.ndarray              # (N, 4) the whole planned reference, 0.1 s
    t_mocap: np.ndarray
    mocap_position: np.ndarray     # (M, 3) x, y, z (m) in the base frame
    mocap_quaternion: np.ndarray   # (M, 4) x, y, z, w
    t_encoder: np.ndarray
    q_encoder: np.ndarray          # (K, 4) m
    t_phys: np.ndarray
    x_phys: np.ndarray             # (P, 4) physical pose, 10 ms (ground truth, not recorded)
    execution: Execution


def _pose_step(robot: Robot, x: np.ndarray, q_target: np.ndarray,
               iterations: int = 4) -> np.ndarray:
    """Newton on q(X) = q_target from the previous pose (stays on the assembly branch)."""
    for _ in range(iterations):
        dq = robot.inverse(x)[0] - q_target
        x = x - np.linalg.solve(robot.dq_dx(x)[0], dq)
    return x


def _saturate(dx: np.ndarray, model: PhysicalModel) -> np.ndarray:
    """Scale a pose error down so that neither its translation nor rotation exceeds the play."""
    pos = math.hypot(dx[0], dx[1]) / model.clearance_max_position_m
    ang = math.degrees(math.hypot(dx[2], dx[3])) / model.clearance_max_angle_deg
    worst = max(pos, ang, 1.0)
    return dx / worst


class Platform:
    """
    The physical platform, one 10 ms tick at a time: the pose the actuators hold, plus play.

    The pose solving the actuators' lengths on the branch it is on (Newton from the previous
    pose), moved by the joint clearance (an actuator-space Ornstein-Uhlenbeck play mapped
    through dX/dq, saturated at the paper's 2 mm / 2.5 deg). Below the hidden loss thresholds
    at the physical pose control is lost: from then on the platform drifts along its
    least-constrained direction whatever the actuators do. `judged` (6 bools, pairs 12 ... 34)
    leaves pairs out of the loss model, as a build's limits leave them out of the monitor.

    `kin` (a monitoring.arithmetic object) runs the per-pose arithmetic in plain floats or the
    compiled core, ~20x faster than numpy on one pose (the closed-loop simulator); without it the
    numpy Robot does (the batch simulator, whose numbers made the shipped bags).
    """

    def __init__(self, robot: Robot, model: PhysicalModel, start: np.ndarray,
                 rng: np.random.Generator, judged: typing.Sequence[bool] = (True,) * 6,
                 kin: typing.Any = None) -> None:
        self.robot, self.model, self.rng, self.kin = robot, model, rng, kin
        self.x_true = np.array(start, dtype=float)
        self.x_phys = self.x_true.copy()
        self.play = np.zeros(4)
        self.beta = math.exp(-CONTROL_PERIOD_S / model.clearance_time_constant_s)
        self.judged = np.asarray(judged, dtype=bool)
        self.loss_time: float | None = None
        self.loss_cause: str | None = None
        self.det_jd = math.nan                # indices of the last physical pose
        self.omega_deg: tuple = (math.nan,) * 6
        self._drift: np.ndarray | None = None

    def _solve(self, q_act: np.ndarray) -> np.ndarray:
        """Solve the pose at q_act on the branch, moved by this tick's play; set the indices."""
        if self.kin is None:
            self.x_true = _pose_step(self.robot, self.x_true, q_act)
            a = self.robot.dq_dx(self.x_true)[0]
            x_phys = self.x_true + _saturate(np.linalg.solve(a, self.play), self.model)
            ind = self.robot.indices(x_phys)
            self.det_jd, self.omega_deg = float(ind.det_jd[0]), tuple(ind.omega_deg[0].tolist())
            return x_phys
        tracked = self.kin.track(tuple(self.x_true.tolist()), q_act.tolist(), 4)
        self.x_true = np.array(tracked.pose)
        # one Newton step towards q_act + play from the solved pose is A^-1 play
        moved = self.kin.track(tracked.pose, (q_act + self.play).tolist(), 1).linear_step
        x_phys = self.x_true + _saturate(np.array(moved if moved is not None else (0.0,) * 4),
                                         self.model)
        ind = self.kin.indices(*x_phys.tolist())
        self.det_jd, self.omega_deg = ind.det_jd, tuple(ind.omega_deg)
        return x_phys

    def step(self, q_act: np.ndarray, t: float) -> np.ndarray:
        """Return the physical pose at time t with the actuators at q_act (m)."""
        model = self.model
        if self.loss_time is not None:
            self.x_phys = self.x_phys + self._drift * model.drift_speed * CONTROL_PERIOD_S
            if self.kin is not None:
                ind = self.kin.indices(*self.x_phys.tolist())
                self.det_jd, self.omega_deg = ind.det_jd, tuple(ind.omega_deg)
            return self.x_phys
        self.play = (self.beta * self.play + math.sqrt(1 - self.beta ** 2)
                     * model.clearance_sigma_m * self.rng.normal(size=4))
        self.x_phys = self._solve(np.asarray(q_act, dtype=float))
        omega = np.array(self.omega_deg)[self.judged]
        det = abs(self.det_jd)
        omega_min = float(np.min(omega)) if len(omega) else math.inf
        if not (det >= model.loss_det_jd and omega_min >= model.loss_omega_deg):
            self.loss_time = t
            self.loss_cause = 'det_jd' if not det >= model.loss_det_jd else 'omega'
            _, _, vt = np.linalg.svd(self.robot.dq_dx(self.x_phys)[0])
            self._drift = vt[-1] * (1 if vt[-1][1] <= 0 else -1)   # the platform sags
        return self.x_phys


def simulate(robot: Robot, x_ref: np.ndarray, model: PhysicalModel, seed: int) -> Simulated:
    """Run one reference trajectory (poses every 0.1 s) through the model."""
    rng = np.random.default_rng(seed)
    t_ref = np.arange(len(x_ref)) * SAMPLE_PERIOD_S
    hold = int(round(model.hold_end_s / SAMPLE_PERIOD_S))
    x_cmd = np.vstack([x_ref, np.repeat(x_ref[-1:], hold, axis=0)])
    t_cmd = np.arange(len(x_cmd)) * SAMPLE_PERIOD_S
    t_ctl = np.arange(0.0, t_cmd[-1] + 1e-9, CONTROL_PERIOD_S)
    q_cmd = robot.inverse(x_cmd)
    q_ref_ctl = np.column_stack([np.interp(t_ctl, t_cmd, q_cmd[:, i]) for i in range(4)])

    alpha = CONTROL_PERIOD_S / model.actuator_time_constant_s
    q_act = q_ref_ctl[0].copy()
    platform = Platform(robot, model, x_cmd[0], rng)
    xs, qs = [], []
    stop_time = t_ctl[-1]
    for k, t in enumerate(t_ctl):
        if platform.loss_time is None:
            q_act = q_act + alpha * (q_ref_ctl[k] - q_act)
            x_phys = platform.step(q_act, t)
            if platform.loss_time is not None:
                stop_time = min(t + model.stop_delay_s, t_ctl[-1])
        else:
            if t > stop_time + 1e-9:
                break
            x_phys = platform.step(q_act, t)
        xs.append(x_phys.copy())
        qs.append(q_act.copy())
    loss_time, cause = platform.loss_time, platform.loss_cause
    t_phys = t_ctl[:len(xs)]
    x_phys_arr = np.array(xs)
    q_arr = np.array(qs)

    t_mocap = np.arange(0.0, t_phys[-1] + 1e-9, MOCAP_PERIOD_S)
    x_m = np.column_stack([np.interp(t_mocap, t_phys, x_phys_arr[:, i]) for i in range(4)])
    noise = rng.normal(size=(len(t_mocap), 3)) * model.mocap_noise_m
    position = np.column_stack([x_m[:, 0], np.zeros(len(t_mocap)), x_m[:, 1]]) + noise
    quaternion = _noisy_quaternions(x_m[:, 2], x_m[:, 3], model.mocap_noise_deg, rng)
    t_enc = np.arange(0.0, t_phys[-1] + 1e-9, ENCODER_PERIOD_S)
    q_enc = np.column_stack([np.interp(t_enc, t_phys, q_arr[:, i]) for i in range(4)])
    q_enc = np.round(q_enc / model.encoder_resolution_m) * model.encoder_resolution_m

    completed = loss_time is None
    n_ref = len(x_ref) if completed else int(math.floor(loss_time / SAMPLE_PERIOD_S)) + 1
    execution = Execution(completed, loss_time,
                          None if completed else min(n_ref - 1, len(x_ref) - 1), cause,
                          float(t_phys[-1]))
    return Simulated(t_ref, x_ref, t_mocap, position, quaternion, t_enc, q_enc, t_phys,
                     x_phys_arr, execution)


def _noisy_quaternions(theta: np.ndarray, psi: np.ndarray, sigma_deg: float,
                       rng: np.random.Generator) -> np.ndarray:
    """Quaternions of Ry(theta) Rz(psi) followed by a small random rotation (x, y, z, w)."""
    from ..kinematics import quaternion_from_angles

    base = quaternion_from_angles(theta, psi)
    rot = rng.normal(size=(len(theta), 3)) * math.radians(sigma_deg)
    half = np.linalg.norm(rot, axis=1, keepdims=True) / 2
    with np.errstate(invalid='ignore', divide='ignore'):
        axis = np.where(half > 0, rot / (2 * half), 0.0)
    dq = np.column_stack([axis * np.sin(half), np.cos(half)])
    return _quat_multiply(base, dq)


def _quat_multiply(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hamilton product of (x, y, z, w) quaternions, row-wise."""
    ax, ay, az, aw = a.T
    bx, by, bz, bw = b.T
    return np.column_stack([
        aw * bx + ax * bw + ay * bz - az * by,
        aw * by - ax * bz + ay * bw + az * bx,
        aw * bz + ax * by - ay * bx + az * bw,
        aw * bw - ax * bx - ay * by - az * bz,
    ])
