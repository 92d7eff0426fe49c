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
A whole session in closed loop, one 10 ms tick at a time (`Session.step`).

Per tick: the reference row -> the contender (the reference sample and the latest measurement,
with its real staleness) -> the command -> controller and actuators (plant A or B) -> the
physical platform (branch-following forward kinematics, joint clearance, loss of control:
sim/physical.py's Platform) -> encoders and motion capture (sim/measurement.py) -> the
monitor's own MonitorCore (the code the node runs) on the measured stream. A latched stop
halts the robot where it is and ends the session, as the builders' controller obeys the
external stop (`on_stop='halt'`), or, with `on_stop='continue'`, is reset as soon as the
monitor allows and counted again (to see where the robot would go). After the reference's last
row the last row is held until the command reaches it (completion) or half the reference's
duration plus max_extra_s passes (a slowed reference may complete late).
SYNTHETIC: a model of the robot, not the robot.
"""

from __future__ import annotations

import dataclasses
import math
import time
import typing

import numpy as np

from .measurement import default_resolution, Measurement, Sensors
from .physical import PhysicalModel, Platform
from .plants import PlantA, PlantAParams, PlantB, PlantBParams
from .references import Reference, TICK_S
from ..contenders import Command, Contender, Context, RefSample
from ..kinematics import PAIR_LABELS, PAPER_DET_JD_LIMIT, PAPER_OMEGA_LIMIT_DEG, Robot
from ..monitoring.arithmetic import arithmetic, CORES
from ..monitoring.config import CoreConfig
from ..monitoring.core import MonitorCore
from ..monitoring.decision import judge, Level, Limits

JOINT_NAMES = ('q13', 'q23', 'q33', 'q42')
HALT_TAIL_S = 0.5          # recorded after a stop or a loss of control, then the session ends
SETTLE_S = 0.5             # recorded after completion


@dataclasses.dataclass(frozen=True)
class SessionConfig:
    plant: str = 'A'
    plant_a: PlantAParams = PlantAParams()
    plant_b: PlantBParams = PlantBParams()
    noise_m: float = 1e-4                  # mocap, 1 sigma, x and z
    noise_deg: float = 0.05                # mocap, 1 sigma, theta and psi
    latency_s: float = 0.0                 # mocap capture -> delivery
    resolution_m: tuple | None = None      # encoders; None: the build's (by its name)
    model: PhysicalModel = PhysicalModel()
    on_stop: str = 'halt'                  # 'halt' | 'continue'
    max_extra_s: float = 10.0             # after the reference: plus half its duration
    core: str = CORES[0]

    def __post_init__(self) -> None:
        if self.plant not in ('A', 'B'):
            raise ValueError(f'plant must be A or B, got {self.plant!r}')
        if self.on_stop not in ('halt', 'continue'):
            raise ValueError(f'on_stop must be halt or continue, got {self.on_stop!r}')


def hidden_truth(model: PhysicalModel, limits: Limits) -> PhysicalModel:
    """
    Scale the loss-of-control thresholds to this session's build (the Table 1 model's).

    PhysicalModel's 0.0135 m^2 and 1.0 deg sit at 0.9 and 1/1.8 of the paper's calibrated
    limits (0.015, 1.80 deg); another build's are put at the same fractions of its limits (its
    smallest judged pair limit), so that a limit means on every build what the paper's means on
    Table 1. With the paper's limits this is the model unchanged.
    """
    judged = [v for v in limits.pair_limits if v > 0.0]
    det = model.loss_det_jd * limits.det_jd_limit / PAPER_DET_JD_LIMIT
    omega = model.loss_omega_deg * min(judged) / PAPER_OMEGA_LIMIT_DEG
    return dataclasses.replace(model, loss_det_jd=det, loss_omega_deg=omega)


class Row(typing.NamedTuple):
    """One tick of the record (q in m, angles in rad, Omega in deg at the physical pose)."""

    t: float
    q_ref: tuple
    q_cmd: tuple
    q_phys: tuple
    x_phys: tuple
    x_meas: tuple
    det_jd: float
    omega: tuple
    stop: bool
    mode: str


class Session:
    """One reference through one contender in closed loop (seeded, deterministic)."""

    def __init__(self, robot: Robot, reference: Reference, contender_factory: typing.Callable,
                 limits: Limits, config: SessionConfig = SessionConfig(), seed: int = 0) -> None:
        self.robot, self.ref, self.limits, self.config = robot, reference, limits, config
        rng = np.random.default_rng(seed)
        g = robot.geometry
        kin = arithmetic(config.core, robot.single.base, robot.single.plat)
        self.contender: Contender = contender_factory(
            Context(robot, kin, limits, tuple(g.q_min), tuple(g.q_max)))
        q0, x0 = reference.q[0], reference.poses[0]
        res = config.resolution_m or default_resolution(g.name)[0]
        self.plant = PlantA(q0, config.plant_a) if config.plant == 'A' \
            else PlantB(q0, config.plant_b, res)
        judged = [lim > 0.0 for lim in limits.pair_limits]
        self.platform = Platform(robot, hidden_truth(config.model, limits), x0, rng, judged, kin)
        self.sensors = Sensors(res, rng, config.noise_m, config.noise_deg, config.latency_s)
        self.monitor = MonitorCore(robot, CoreConfig(limits=limits, initial_pose=tuple(x0),
                                                     core=config.core))
        self.k = 0
        self.q_act = np.array(q0, dtype=float)
        self.x_phys = self.platform.step(self.q_act, 0.0)
        self.stops = 0
        self.first_stop_s: float | None = None
        self.stop_reasons: list[str] = []
        self._released = False
        self._in_stop = False
        self._oscillation_at: float | None = None
        self.halted_at: float | None = None
        self.held_q: np.ndarray | None = None
        self.completed_at: float | None = None
        self.step_ns: list[int] = []
        self.saturated_ticks = 0
        self.done = False
        self.meas: Measurement | None = None

    # --- one tick ---------------------------------------------------------------------------

    def _reference(self) -> RefSample:
        n = len(self.ref.q)
        k = min(self.k, n - 1)
        return RefSample(k, self.k * TICK_S, tuple(self.ref.q[k].tolist()),
                         tuple(self.ref.poses[k].tolist()), k == n - 1)

    def _monitor(self, t: float, meas: Measurement) -> bool:
        mon = self.monitor
        mon.on_joint_state(JOINT_NAMES, meas.q, t if t > 0 else 1e-9, t, t)
        if meas.fresh and meas.pose is not None:
            mon.on_robot_pose(max(meas.pose_stamp, 1e-9), meas.pose, t, t)
        mon.tick(t)
        stopped = mon.latch.stopped
        if not stopped:
            self._released = True
        elif self.config.on_stop == 'continue' and self._released:
            mon.reset(t)
        return stopped

    def step(self) -> Row | None:
        """Advance one tick; None once the session has ended."""
        if self.done:
            return None
        t = self.k * TICK_S
        ref = self._reference()
        meas = self.meas = self.sensors.measure(t, self.q_act, self.x_phys)
        stopped = self._monitor(t, meas)
        if stopped and (self._released or t >= 0.2) and not self._in_stop:
            self.stops += 1
            self.first_stop_s = t if self.first_stop_s is None else self.first_stop_s
            self.stop_reasons.append(self.monitor.latch.latched.name or str(
                int(self.monitor.latch.latched)))
        self._in_stop = stopped and (self._released or t >= 0.2)
        if self._in_stop and self.config.on_stop == 'halt' and self.halted_at is None:
            self.halted_at, self.held_q = t, np.array(meas.q)
        if self.halted_at is not None:
            command = Command(tuple(self.held_q.tolist()), 'halted', math.nan)
        else:
            # the step's CPU time (this thread's): a busy machine's preemption is not its cost
            start = time.thread_time_ns()
            command = self.contender.step(ref, meas)
            self.step_ns.append(time.thread_time_ns() - start)
        if self.completed_at is None and command.progress >= len(self.ref.q) - 1:
            self.completed_at = t
        row = Row(t, ref.q, command.q, tuple(self.q_act.tolist()), tuple(self.x_phys.tolist()),
                  meas.pose if meas.pose is not None else (math.nan,) * 4,
                  self.platform.det_jd, self.platform.omega_deg, stopped, command.mode)
        # the controller and actuators over the next 10 ms, then the platform
        self.q_act = np.array(self.plant.step(np.asarray(command.q, dtype=float)), dtype=float)
        self.saturated_ticks += bool(self.plant.saturated)
        self.k += 1
        self.x_phys = self.platform.step(self.q_act, self.k * TICK_S)
        self.done = self._ended(self.k * TICK_S)
        return row

    def _ended(self, t: float) -> bool:
        ends = [self.halted_at, self.platform.loss_time]
        if self.plant.oscillation_stop and self._oscillation_at is None:
            self._oscillation_at = t
        ends.append(self._oscillation_at)
        if any(e is not None and t > e + HALT_TAIL_S - 1e-9 for e in ends):
            return True
        if self.completed_at is not None and t > self.completed_at + SETTLE_S - 1e-9:
            return True
        return t > 1.5 * self.ref.duration_s + self.config.max_extra_s - 1e-9

    def run(self) -> list[Row]:
        rows = []
        while (row := self.step()) is not None:
            rows.append(row)
        return rows

    # --- the record ----------------------------------------------------------------------------

    def summary(self, rows: list[Row]) -> dict[str, typing.Any]:
        """Return the run's numbers (docs/simulation.md says what each is)."""
        lim = self.limits
        q_ref = np.array([r.q_ref for r in rows])
        q_cmd = np.array([r.q_cmd for r in rows])
        q_phys = np.array([r.q_phys for r in rows])
        x_phys = np.array([r.x_phys for r in rows])
        det = np.array([r.det_jd for r in rows])
        omega = np.array([r.omega for r in rows])
        below = sum(judge(d, float(np.min(o)), 0, lim, o)[0] == Level.STOP
                    for d, o in zip(det, omega))
        judged = np.array([v > 0 for v in lim.pair_limits])
        n = len(self.ref.q)
        k_ref = np.minimum(np.arange(len(rows)), n - 1)
        x_ref = self.ref.poses[k_ref]
        # deviations and speeds while the contender commands (not once a stop halted the robot)
        active = np.array([r.mode != 'halted' for r in rows])
        dev_q = np.max(np.abs(q_cmd - q_ref), axis=1)[active]
        dev_x = x_phys[active] - x_ref[active]
        g = self.robot.geometry
        lo, hi = np.array(g.q_min), np.array(g.q_max)
        moved = np.max(np.abs(np.diff(q_cmd, axis=0)), axis=1) / TICK_S
        speed = moved[active[1:]] if np.any(active[1:]) else np.zeros(1)
        steps = np.array(self.step_ns, dtype=float) / 1000.0 if self.step_ns else np.zeros(1)
        return {
            'stops': self.stops,
            'first_stop_s': self.first_stop_s,
            'stop_reasons': self.stop_reasons,
            'samples_below_limit': int(below),
            'loss_of_control': self.platform.loss_time is not None,
            'loss_of_control_s': self.platform.loss_time,
            'min_abs_det_jd': float(np.min(np.abs(det))),
            'min_omega_deg': float(np.min(omega[:, judged])),
            'dev_q_max_mm': float(np.max(dev_q) * 1000),
            'dev_q_rms_mm': float(np.sqrt(np.mean(dev_q ** 2)) * 1000),
            'dev_x_max_mm': float(np.max(np.hypot(dev_x[:, 0], dev_x[:, 1])) * 1000),
            'dev_x_max_deg': float(np.degrees(np.max(np.abs(dev_x[:, 2:])))),
            'completed': self.completed_at is not None and self.halted_at is None
            and self.platform.loss_time is None and not self.plant.oscillation_stop,
            'completion_s': self.completed_at,
            'duration_s': self.ref.duration_s,
            'qlim_violations': {
                'command': int(np.sum(np.any((q_cmd < lo) | (q_cmd > hi), axis=1))),
                'physical': int(np.sum(np.any((q_phys < lo) | (q_phys > hi), axis=1)))},
            'peak_cmd_speed_mm_s': float(np.max(speed) * 1000),
            'motor_saturation_s': self.saturated_ticks * TICK_S,
            'oscillation_stop': bool(self.plant.oscillation_stop),
            'step_us_p50': float(np.percentile(steps, 50)),
            'step_us_p99': float(np.percentile(steps, 99)),
            'step_us_max': float(np.max(steps)),
        }


CSV_COLUMNS = (['t_s'] + [f'{a}_{s}' for s in ('ref', 'cmd', 'phys') for a in JOINT_NAMES]
               + ['x_phys', 'z_phys', 'theta_phys', 'psi_phys', 'x_meas', 'z_meas',
                  'theta_meas', 'psi_meas', 'det_jd'] + [f'omega_{p}' for p in PAIR_LABELS]
               + ['stop', 'mode'])


def csv_lines(rows: typing.Iterable[Row]) -> typing.Iterator[str]:
    """Yield the per-tick record as CSV lines (header first)."""
    yield ','.join(CSV_COLUMNS)
    for r in rows:
        values = [r.t, *r.q_ref, *r.q_cmd, *r.q_phys, *r.x_phys, *r.x_meas, r.det_jd, *r.omega]
        yield ','.join([f'{r.t:.2f}'] + [repr(float(v)) for v in values[1:]]
                       + [str(int(r.stop)), r.mode])
