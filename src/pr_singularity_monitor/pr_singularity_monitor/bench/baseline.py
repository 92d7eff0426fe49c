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
The robot builders' method, reimplemented for the benchmark.

Each OTS from the paper's nonlinear system (eqs. 6, 18, 20 with v_y = 0; 5 unknowns per
actuator) solved by Newton-Raphson warm-started from the previous sample in plain floats
(FloatNewton, at the builders' tolerance), or cold by scipy.optimize.root.
Only the benchmark and tests use it; the product uses the closed form.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.optimize import root

from ..kinematics import PAIRS, Robot, rotation


def _tws(robot: Robot, pose: np.ndarray) -> np.ndarray:
    """Return the unit TWS (z_j; r_j x z_j) of the four actuators at O_m (eq. 17), shape (4, 6)."""
    legs = robot.legs(pose)[0]
    z = legs / np.linalg.norm(legs, axis=1, keepdims=True)
    r = (rotation(pose[2], pose[3]) @ robot.geometry.platform_points.T).T
    return np.hstack([z, np.cross(r, z)])


def _system(tws: np.ndarray, i: int, theta: float):
    """F(u) and its Jacobian for OTS i, u = (wx, wy, wz, vx, vz)."""
    locked = [j for j in range(4) if j != i]
    # reciprocal product (w; v) o (f; m) = w . m + v . f, with v = (vx, 0, vz)
    lin = np.array([[tws[j, 3], tws[j, 4], tws[j, 5], tws[j, 0], tws[j, 2]] for j in locked])
    c, s = math.cos(theta), math.sin(theta)

    def f(u: np.ndarray) -> np.ndarray:
        return np.array([*(lin @ u), u[0] ** 2 + u[1] ** 2 + u[2] ** 2 - 1.0, c * u[0] - s * u[2]])

    def jac(u: np.ndarray) -> np.ndarray:
        return np.vstack([lin, [2 * u[0], 2 * u[1], 2 * u[2], 0, 0], [c, 0, -s, 0, 0]])

    return f, jac


def root_ots(robot: Robot, pose: np.ndarray) -> np.ndarray:
    """Return the four OTSs (4, 5) by scipy.optimize.root from a fixed cold start."""
    tws = _tws(robot, pose)
    out = np.empty((4, 5))
    for i in range(4):
        f, jac = _system(tws, i, float(pose[2]))
        out[i] = root(f, np.array([0.3, 0.9, 0.3, 0.1, 0.1]), jac=jac, method='hybr',
                      tol=1e-13).x
    return out


def indices_from_ots(robot: Robot, pose: np.ndarray, ots: np.ndarray) -> tuple[float, np.ndarray]:
    """det_jd (as the builders compute it, det of dq/dX) and the six Omega_ij (deg)."""
    det = float(np.linalg.det(robot.dq_dx(pose)[0]))
    w = ots[:, :3] / np.linalg.norm(ots[:, :3], axis=1, keepdims=True)
    omega = np.array([math.degrees(math.acos(min(1.0, abs(float(w[i] @ w[j])))))
                      for i, j in PAIRS])
    return det, omega


def solve_dense(a: list[list[float]], b: list[float]) -> list[float] | None:
    """Solve a x = b for x (n x n, plain floats, Gaussian elimination with partial pivoting)."""
    n = len(b)
    m = [row[:] + [rhs] for row, rhs in zip(a, b)]
    for col in range(n):
        piv = max(range(col, n), key=lambda r: abs(m[r][col]))
        if abs(m[piv][col]) < 1e-14:
            return None
        m[col], m[piv] = m[piv], m[col]
        top = m[col]
        for r in range(col + 1, n):
            row = m[r]
            f = row[col] / top[col]
            if f:
                for c in range(col, n + 1):
                    row[c] -= f * top[c]
    x = [0.0] * n
    for r in range(n - 1, -1, -1):
        row = m[r]
        x[r] = (row[n] - sum(row[c] * x[c] for c in range(r + 1, n))) / row[r]
    return x


class FloatNewton:
    """
    The builders' method written as we would write our own.

    Per OTS, Newton-Raphson on the 5-equation system (three reciprocity equations with the locked
    actuators' TWS, |w| = 1 and the RPU constraint cos(theta) w_x = sin(theta) w_z), warm-started
    from the previous sample, at their tolerance (max |F| < 1e-7) and iteration cap (30), in plain
    floats; det_jd as the determinant of dq/dX by the same closed form as ours, Omega from acos of
    the axis dots.
    """

    def __init__(self, robot: Robot, tol: float = 1e-7, max_iter: int = 30) -> None:
        self.base = [tuple(float(v) for v in row) for row in robot.geometry.base_points]
        self.plat = [tuple(float(v) for v in row) for row in robot.geometry.platform_points]
        self.tol, self.max_iter = tol, max_iter
        self.prev: list[list[float]] | None = None
        self.iterations: list[int] = []

    def indices(self, x: float, z: float, theta: float, psi: float) -> tuple[float, list[float]]:
        from ..kinematics.closed_form import adjugate, leg_rows

        ct, st, cp, sp = math.cos(theta), math.sin(theta), math.cos(psi), math.sin(psi)
        tws = []
        for (bx, by, bz), (px, py, pz) in zip(self.base, self.plat):
            rx, ry, rz = ct * (cp * px - sp * py) + st * pz, sp * px + cp * py, \
                -st * (cp * px - sp * py) + ct * pz           # R p
            lx, ly, lz = x + rx - bx, ry - by, z + rz - bz
            n = math.sqrt(lx * lx + ly * ly + lz * lz)
            fx, fy, fz = lx / n, ly / n, lz / n
            tws.append((fx, fy, fz, ry * fz - rz * fy, rz * fx - rx * fz, rx * fy - ry * fx))
        out = []
        for i in range(4):
            lin = [[t[3], t[4], t[5], t[0], t[2]] for j, t in enumerate(tws) if j != i]
            u = [0.0, 1.0, 0.0, 0.0, 0.0] if self.prev is None else self.prev[i][:]
            k = 0
            for k in range(self.max_iter):
                f = [sum(a * b for a, b in zip(row, u)) for row in lin]
                f += [u[0] * u[0] + u[1] * u[1] + u[2] * u[2] - 1.0, ct * u[0] - st * u[2]]
                if max(abs(v) for v in f) < self.tol:
                    break
                jac = lin + [[2 * u[0], 2 * u[1], 2 * u[2], 0.0, 0.0], [ct, 0.0, -st, 0.0, 0.0]]
                step = solve_dense(jac, f)
                if step is None:
                    break
                u = [a - b for a, b in zip(u, step)]
            self.iterations.append(k)
            out.append(u)
        self.prev = out
        det, _ = adjugate(leg_rows(math, self.base, self.plat, x, z, theta, psi)[0])
        omega = []
        for i, j in PAIRS:
            wi, wj = out[i][:3], out[j][:3]
            ni, nj = math.sqrt(sum(v * v for v in wi)), math.sqrt(sum(v * v for v in wj))
            dot = abs(sum(a * b for a, b in zip(wi, wj))) / (ni * nj)
            omega.append(math.degrees(math.acos(min(1.0, dot))))
        return det, omega
