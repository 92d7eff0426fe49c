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
Synthetic singular references for any build: out to below the limits and back, at 10 ms.

From the pose farthest from the limits on a coarse grid around mid-stroke (start_pose), along
the first of a fixed list of pose directions whose straight path reaches r <= depth (r = the
monitor's relative index, 1 at the limit) without det_jd changing sign, inside the workspace
bounds and the strokes: a cosine out-and-back whose fastest actuator peaks at `speed_m_s`,
with a hold at each end. SYNTHETIC, for builds without a singular run.
"""

from __future__ import annotations

import math
import typing

import numpy as np

from .references import TICK_S
from ..importers.pr4dof_refs import poses_from_lengths, RefFileError
from ..kinematics import Robot
from ..monitoring.decision import Limits

DIRECTIONS = tuple(np.array(d, dtype=float) for d in (
    (0, 0, 0, 1), (0, 0, 0, -1), (1, 0, 0, 0), (-1, 0, 0, 0), (0, 0, 1, 0), (0, 0, -1, 0),
    (0, 1, 0, 0), (0, -1, 0, 0), (1, 0, 0, 1), (-1, 0, 0, -1), (1, 0, 1, 0), (-1, 0, -1, 0)))
"""Unit steps in (x m, z m, theta rad, psi rad), tried in this order."""


def ratio_of(robot: Robot, poses: np.ndarray, limits: Limits) -> tuple[np.ndarray, np.ndarray]:
    """Return r and det_jd of each pose (judged pairs only)."""
    ind = robot.indices(poses)
    lim = np.array(limits.pair_limits)
    judged = lim > 0
    r_om = np.min(ind.omega_deg[:, judged] / lim[judged], axis=1)
    return np.minimum(np.abs(ind.det_jd) / limits.det_jd_limit, r_om), ind.det_jd


def start_pose(robot: Robot, limits: Limits) -> np.ndarray:
    """Find the pose farthest from the limits on a coarse grid, inside strokes and bounds."""
    g = robot.geometry
    q_mid = (np.array(g.q_min) + np.array(g.q_max)) / 2.0
    grid = [poses_from_lengths(robot, q_mid[None, :], (0.0, float(np.mean(q_mid)), 0.0,
                                                       0.0)).poses[0]]
    z_mid = float(grid[0][1])
    for x in (-0.1, -0.05, 0.0, 0.05, 0.1):
        for dz in (-0.1, -0.05, 0.0, 0.05, 0.1):
            for th in (-15.0, 0.0, 15.0):
                for ps in (-15.0, 0.0, 15.0):
                    grid.append(np.array([x, z_mid + dz, math.radians(th), math.radians(ps)]))
    poses = np.array(grid)
    q = robot.inverse(poses)
    inside = (np.all((q >= np.array(g.q_min)) & (q <= np.array(g.q_max)), axis=1)
              & (poses[:, 1] >= g.z_min))
    r, _ = ratio_of(robot, poses, limits)
    r = np.where(inside & np.isfinite(r), r, -np.inf)
    return poses[int(np.argmax(r))]


def singular_reference(robot: Robot, limits: Limits, depth: float = 0.6,
                       speed_m_s: float = 0.02, hold_s: float = 2.0,
                       start: typing.Sequence[float] | None = None) -> np.ndarray:
    """Poses (N, 4) every 10 ms, out to r <= depth and back; ValueError if no direction can."""
    x0 = np.asarray(start, dtype=float) if start is not None else start_pose(robot, limits)
    g = robot.geometry
    r0, det0 = ratio_of(robot, x0[None, :], limits)
    if not r0[0] > 1.2:
        raise ValueError(f'the start pose is already near the limits (r = {r0[0]:.2f})')
    scale = np.array([0.001, 0.001, math.radians(0.1), math.radians(0.1)])   # per step
    for d in DIRECTIONS:
        path = x0 + np.arange(1, 1501)[:, None] * (d * scale)[None, :]
        q = robot.inverse(path)
        ok = ((path[:, 1] >= g.z_min) & (np.abs(path[:, 2]) <= g.theta_max)
              & (np.abs(path[:, 3]) <= g.psi_max)
              & np.all((q >= np.array(g.q_min)) & (q <= np.array(g.q_max)), axis=1))
        r, det = ratio_of(robot, path, limits)
        same = np.sign(det) == np.sign(det0[0])
        bad = ~(ok & same)
        reach = np.nonzero(r <= depth)[0]
        if not len(reach) or (np.any(bad) and np.argmax(bad) <= reach[0]):
            continue
        end = path[reach[0]]
        return _out_and_back(robot, x0, end, speed_m_s, hold_s)
    raise ValueError('no direction reaches the limits inside the workspace and the strokes '
                     'on this assembly mode')


def _out_and_back(robot: Robot, a: np.ndarray, b: np.ndarray, speed: float,
                  hold_s: float) -> np.ndarray:
    """Cosine ramp a -> b -> a; the fastest actuator peaks at speed (m/s)."""
    s = np.linspace(0.0, 1.0, 201)
    q = robot.inverse(a + s[:, None] * (b - a))
    span = float(np.max(np.sum(np.abs(np.diff(q, axis=0)), axis=0)))   # path length per leg
    duration = max(1.0, math.pi / 2.0 * span / speed)                     # cosine: peak pi/2 avg
    n = int(round(duration / TICK_S))
    u = 0.5 * (1.0 - np.cos(math.pi * np.arange(n + 1) / n))
    out = a + u[:, None] * (b - a)
    hold = int(round(hold_s / TICK_S))
    return np.vstack([np.repeat(a[None, :], hold, axis=0), out,
                      np.repeat(b[None, :], hold // 2, axis=0), out[::-1],
                      np.repeat(a[None, :], hold, axis=0)])


def write_csv(path: typing.Any, poses: np.ndarray) -> None:
    """Write the poses as a 10 ms pose CSV that `simulate` reads."""
    lines = ['t_s,x_m,z_m,theta_rad,psi_rad']
    lines += [f'{k * TICK_S:.2f},' + ','.join(repr(float(v)) for v in row)
              for k, row in enumerate(poses)]
    with open(path, 'w') as fh:
        fh.write('\n'.join(lines) + '\n')


__all__ = ['RefFileError', 'singular_reference', 'write_csv']
