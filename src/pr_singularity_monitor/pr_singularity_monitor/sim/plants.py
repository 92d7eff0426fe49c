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
The controller and actuators: commanded lengths in, actuator lengths out, one 10 ms tick.

Plant A is the robot as its one replay log shows it (sim/plant_fit.py): per actuator a delay,
a first-order lag and a bias. Plant B is the builders' PID law on a mass + viscous + Coulomb
actuator, with their 5 V force clamp and their Motor node's oscillation stop; the actuator's
mass and friction are not in their repository, so they are parameters (docs/simulation.md).
SYNTHETIC: models, not the robot.
"""

from __future__ import annotations

import collections
import dataclasses
import math
import typing

import numpy as np

from .references import TICK_S


@dataclasses.dataclass(frozen=True)
class PlantAParams:
    """
    Delay + lag + bias per actuator (q13, q23, q33, q42).

    Defaults: fitted by sim/plant_fit.py to the builders' TR15 replay log (replay/CF1_V1 of
    Lab-Robotica-UPV/pr_4dof at ccc09bb: mod_qind_* in, med_qind_* out, rows 1-4171, before
    the releaser acts); residual rms 0.10 / 0.33 / 0.53 / 0.76 mm (docs/simulation.md).
    """

    delay_s: tuple[float, ...] = (0.02, 0.04, 0.02, 0.01)
    tau_s: tuple[float, ...] = (0.04, 0.0, 0.0, 0.36)
    bias_m: tuple[float, ...] = (-1.392e-4, -5.463e-4, 2.338e-4, -4.708e-4)


class PlantA:
    """y[k+1] = (1 - a) y[k] + a u[k + 1 - d] + bias, a = 1 - exp(-T / tau), d >= 1 tick."""

    name = 'A'

    def __init__(self, q0: typing.Sequence[float], params: PlantAParams = PlantAParams()) -> None:
        self.params = params
        self.delay = [max(1, int(round(d / TICK_S))) for d in params.delay_s]
        self.alpha = [1.0 if t <= 0 else 1.0 - math.exp(-TICK_S / t) for t in params.tau_s]
        self.bias = np.asarray(params.bias_m, dtype=float)
        self.state = np.asarray(q0, dtype=float).copy()      # the lag's output, without bias
        depth = max(self.delay)
        self.commands: collections.deque = collections.deque(
            [self.state.copy()] * depth, maxlen=depth)
        self.saturated = False
        self.oscillation_stop = False

    @property
    def q(self) -> np.ndarray:
        """Return the actuators' lengths now (m)."""
        return self.state + self.bias

    def step(self, q_cmd: np.ndarray, q_measured: np.ndarray | None = None) -> np.ndarray:
        """Take this tick's command; return the lengths at the next tick (m)."""
        self.commands.append(np.asarray(q_cmd, dtype=float))
        for i in range(4):
            u = self.commands[-self.delay[i]][i]
            self.state[i] += self.alpha[i] * (u - self.state[i])
        return self.q


@dataclasses.dataclass(frozen=True)
class PlantBParams:
    """
    The builders' PID (pid_controller.cpp, pdg_pid.yaml) on a 1-DOF actuator per leg.

    Gains: their 3UPS set (`gains='3ups'`) or 5P set; volts = force / vp_conversion (28.4628
    N/V legs 1-3, 246.6779 N/V leg 4), clamped at v_sat 5 V (142 N / 1233 N); the Motor's
    oscillation monitor (alpha 0.9, 5 V^2). m_eff_kg, viscous and Coulomb friction are OUR
    ASSUMPTIONS (their repository has no motor data): swept in docs/simulation.md.
    """

    gains: str = '3ups'
    m_eff_kg: float = 10.0       # legs 1-3; leg 4 is geared: this times LEG4_GEAR**2
    viscous_n_s_m: tuple[float, ...] = (200.0, 200.0, 200.0, 2000.0)
    coulomb_n: tuple[float, ...] = (5.0, 5.0, 5.0, 40.0)
    vp_conversion_n_v: tuple[float, ...] = (28.4628, 28.4628, 28.4628, 246.6779)
    v_sat_v: float = 5.0
    ewma_alpha: float = 0.9
    oscillation_var_v2: float = 5.0
    substeps: int = 10


LEG4_GEAR = 13.0 / 3.0
"""Leg 4's gearbox (their encoders' factor 3/13): its reflected inertia is 18.8 times a leg's."""

GAINS = {  # (Kp N/m, Kv N s/m, Ki N/(m s)) for legs 1-3, leg 4 (pdg_pid.yaml)
    '3ups': ((27394.2003, 109.7532, 5000.0), (255168.2203, 17927.4511, 50000.0)),
    '5p': ((27394.2003, 509.7532, 4000.0), (205168.2203, 12927.4511, 40000.0)),
}


class PlantB:
    """
    Their PID law at 10 ms on the encoders, and a mass + friction actuator per leg.

    u = -Kp e - Kv v - Ki I with e = q_enc - q_ref, v the backward difference of the encoders,
    I = I_committed + T e_previous; |u| > the 5 V force: clamped and I not committed
    (conditional integration). The force is held over the tick and m qdd = u - c qd - Fc sign(qd)
    is integrated in substeps (semi-implicit Euler; stiction while |u - c qd| <= Fc). Their
    Motor: per leg an EWMA mean and variance of the volts (var <- a (var + (1 - a) d^2), then
    mean <- mean + (1 - a) d, d = V - mean); var > 5 V^2 on any leg ends the run with every
    motor at 0 V (oscillation_stop).
    """

    name = 'B'

    def __init__(self, q0: typing.Sequence[float], params: PlantBParams = PlantBParams(),
                 resolution_m: typing.Sequence[float] = (2e-5, 2e-5, 2e-5, 2.3077e-6)) -> None:
        if params.gains not in GAINS:
            raise ValueError(f"plant B gains must be one of {', '.join(GAINS)}")
        if not (math.isfinite(params.m_eff_kg) and params.m_eff_kg > 0):
            raise ValueError(f'm_eff_kg must be > 0, got {params.m_eff_kg}')
        self.params = params
        legs, leg4 = GAINS[params.gains]
        self.kp, self.kv, self.ki = (np.array([legs[j]] * 3 + [leg4[j]]) for j in range(3))
        self.vp = np.asarray(params.vp_conversion_n_v, dtype=float)
        self.fmax = params.v_sat_v * self.vp
        self.mass = np.array([params.m_eff_kg] * 3 + [params.m_eff_kg * LEG4_GEAR ** 2])
        self.c = np.asarray(params.viscous_n_s_m, dtype=float)
        self.fc = np.asarray(params.coulomb_n, dtype=float)
        self.res = np.asarray(resolution_m, dtype=float)
        self.pos = np.asarray(q0, dtype=float).copy()
        self.vel = np.zeros(4)
        self.integral = np.zeros(4)
        self.last_error = np.zeros(4)
        self.last_enc: np.ndarray | None = None
        self.v_mean: np.ndarray | None = None
        self.v_var = np.zeros(4)
        self.saturated = False
        self.oscillation_stop = False

    @property
    def q(self) -> np.ndarray:
        return self.pos

    def _control(self, q_cmd: np.ndarray) -> np.ndarray:
        """Compute the PID's clamped force for this tick (N); update the integral and Motor."""
        p = self.params
        enc = np.round(self.pos / self.res) * self.res
        v = np.zeros(4) if self.last_enc is None else (enc - self.last_enc) / TICK_S
        self.last_enc = enc
        e = enc - np.asarray(q_cmd, dtype=float)
        trial = self.integral + TICK_S * self.last_error
        self.last_error = e
        force = -self.kp * e - self.kv * v - self.ki * trial
        clamped = np.abs(force) > self.fmax
        self.integral = np.where(clamped, self.integral, trial)
        force = np.clip(force, -self.fmax, self.fmax)
        self.saturated = bool(np.any(clamped))
        volts = force / self.vp
        if self.v_mean is None:
            self.v_mean = volts.copy()
        a = p.ewma_alpha
        d = volts - self.v_mean
        self.v_var = a * (self.v_var + (1.0 - a) * d * d)
        self.v_mean = self.v_mean + (1.0 - a) * d
        if np.any(self.v_var > p.oscillation_var_v2) or not np.all(np.isfinite(volts)):
            self.oscillation_stop = True
        return np.zeros(4) if self.oscillation_stop else force

    def step(self, q_cmd: np.ndarray, q_measured: np.ndarray | None = None) -> np.ndarray:
        """One controller period with this command; return the lengths at the next tick."""
        force = np.zeros(4) if self.oscillation_stop else self._control(q_cmd)
        p = self.params
        h = TICK_S / p.substeps
        pos, vel = self.pos.tolist(), self.vel.tolist()
        legs = zip(force.tolist(), self.c.tolist(), self.fc.tolist(), self.mass.tolist())
        for i, (f, c, fc, m) in enumerate(legs):
            x, v = pos[i], vel[i]
            for _ in range(p.substeps):          # plain floats: 4 legs x substeps per tick
                drive = f - c * v
                if v == 0.0 and abs(drive) <= fc:
                    continue                     # stiction: the force cannot beat Fc
                friction = fc * math.copysign(1.0, v if v != 0.0 else drive)
                new = v + h * (drive - friction) / m
                # Coulomb friction stops a moving actuator; it never reverses it
                v = 0.0 if v != 0.0 and (new > 0.0) != (v > 0.0) else new
                x += h * v
            pos[i], vel[i] = x, v
        self.pos, self.vel = np.array(pos), np.array(vel)
        return self.pos


PLANTS = ('A', 'B')
