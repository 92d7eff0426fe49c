"""The robot builders' method, reimplemented for the benchmark: each OTS from the paper's
nonlinear system (eqs. 6, 18, 20 with v_y = 0; 5 unknowns per actuator) solved by
Newton-Raphson warm-started from the previous sample, or cold by scipy.optimize.root.
Only the benchmark and tests use it; the product uses the closed form.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.optimize import root

from ..kinematics import PAIRS, Robot, rotation


def _tws(robot: Robot, pose: np.ndarray) -> np.ndarray:
    """Unit TWS (z_j; r_j x z_j) of the four actuators at O_m (eq. 17), shape (4, 6)."""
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


def newton_ots(robot: Robot, pose: np.ndarray, start: np.ndarray | None,
               tol: float = 1e-12, max_iter: int = 30) -> np.ndarray:
    """The four OTSs (4, 5) by Newton-Raphson, warm-started from start (4, 5) when given."""
    tws = _tws(robot, pose)
    out = np.empty((4, 5))
    for i in range(4):
        f, jac = _system(tws, i, float(pose[2]))
        u = np.array([0.0, 1.0, 0.0, 0.0, 0.0]) if start is None else start[i].copy()
        for _ in range(max_iter):
            fu = f(u)
            if np.max(np.abs(fu)) < tol:
                break
            u = u - np.linalg.solve(jac(u), fu)
        out[i] = u
    return out


def root_ots(robot: Robot, pose: np.ndarray) -> np.ndarray:
    """The four OTSs (4, 5) by scipy.optimize.root from a fixed cold start."""
    tws = _tws(robot, pose)
    out = np.empty((4, 5))
    for i in range(4):
        f, jac = _system(tws, i, float(pose[2]))
        out[i] = root(f, np.array([0.3, 0.9, 0.3, 0.1, 0.1]), jac=jac, method="hybr",
                      tol=1e-13).x
    return out


def indices_from_ots(robot: Robot, pose: np.ndarray, ots: np.ndarray) -> tuple[float, np.ndarray]:
    """det_jd (as the builders compute it, det of dq/dX) and the six Omega_ij (deg)."""
    det = float(np.linalg.det(robot.dq_dx(pose)[0]))
    w = ots[:, :3] / np.linalg.norm(ots[:, :3], axis=1, keepdims=True)
    omega = np.array([math.degrees(math.acos(min(1.0, abs(float(w[i] @ w[j]))))) for i, j in PAIRS])
    return det, omega
