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
The 3UPS+RPU robot: inverse kinematics, constraint residual, Jacobians and singularity indices.

Pose X = (x_m, z_m, theta, psi) in metres and radians (y_m = 0); actuator lengths
q = (q13, q23, q33, q42) in metres. Every method accepts X of shape (4,) or (N, 4) and is
vectorised over poses.
"""

from __future__ import annotations

import math
import pathlib
import typing

import numpy as np

from .closed_form import indices_core
from .forward import compiled_core, solve as forward_solve
from .geometry import Geometry
from .indices import Classification, classify, Indices
from .rotation import rotation, rotation_derivatives
from .screws import PAIRS
from .single import SinglePose

ACTUATORS: tuple[str, ...] = ('q13', 'q23', 'q33', 'q42')
"""Names of the active joints, limbs 1..4 (paper notation)."""

_PAIR_I = np.array([i for i, _ in PAIRS])
_PAIR_J = np.array([j for _, j in PAIRS])


def _inverse_norm(n: np.ndarray, scale: np.ndarray) -> np.ndarray:
    """1 / n, NaN where the OTS has no screw axis (a pure translation)."""
    return np.where(n <= 1e-12 * scale, np.nan, 1.0 / n)


CHUNK = 65_536
"""Poses per vectorised block in indices(), bounding peak memory for very large batches."""


def as_poses(x: np.ndarray | typing.Sequence[float]) -> np.ndarray:
    """X as a float (N, 4) array; raises ValueError for any other shape."""
    arr = np.asarray(x, dtype=float)
    if arr.ndim == 1:
        arr = arr[None, :]
    if arr.ndim != 2 or arr.shape[1] != 4:
        raise ValueError(f'pose array must have shape (4,) or (N, 4), got {np.shape(x)}')
    return arr


class ForwardSolutions(typing.NamedTuple):
    """Real forward-kinematics solutions for one q, with their singularity indices."""

    poses: np.ndarray          # (K, 4) x, z (m), theta, psi (rad)
    det_jd: np.ndarray         # (K,) sign = assembly mode side
    omega_deg: np.ndarray      # (K, 6)
    omega_min_deg: np.ndarray  # (K,)
    dominant_pair: np.ndarray  # (K, 2)
    feasible: np.ndarray       # (K,) inside z_min, angle bounds (actuator strokes are q's own)
    residual_m: np.ndarray     # (K,) max |q(X) - q|
    complex_candidates: int    # non-real roots of the resultant (an upper bound, see README)
    reason: str                # why the result is empty, "" otherwise


class Robot:
    """Kinematic model of one 3UPS+RPU build."""

    def __init__(self, geometry: Geometry) -> None:
        self.geometry = geometry
        self._base = geometry.base_points
        self._platform = geometry.platform_points
        self.single = SinglePose(self._base, self._platform)
        """Plain-float indices of one pose (the monitor's hot path), same results as indices()."""

    @classmethod
    def default(cls) -> Robot:
        """Return the robot of Table 1."""
        return cls(Geometry.default())

    @classmethod
    def from_yaml(cls, path: str | pathlib.Path) -> Robot:
        """Load a robot from a geometry file in the layout of the shipped geometry.yaml."""
        return cls(Geometry.from_yaml(path))

    def legs(self, x: np.ndarray) -> np.ndarray:
        """Leg vectors P1 - P0 in O_f for limbs 1..4, shape (N, 4, 3), metres (eqs. 10, 11)."""
        poses = as_poses(x)
        rot = rotation(poses[:, 2], poses[:, 3])
        origin = np.stack([poses[:, 0], np.zeros(len(poses)), poses[:, 1]], axis=-1)
        attached = np.einsum('nab,lb->nla', rot, self._platform)
        return origin[:, None, :] + attached - self._base[None, :, :]

    def inverse(self, x: np.ndarray) -> np.ndarray:
        """Inverse kinematics q(X), shape (N, 4), metres."""
        return np.linalg.norm(self.legs(x), axis=-1)

    def residual(self, x: np.ndarray, q: np.ndarray) -> np.ndarray:
        """
        Return the constraint residual Phi_i(X, q) = q_i^2 - |leg_i(X)|^2 of eq. (15).

        Shape (N, 4), m^2.
        """
        q_arr = np.atleast_2d(np.asarray(q, dtype=float))
        return q_arr ** 2 - np.sum(self.legs(x) ** 2, axis=-1)

    def _leg_derivatives(self, poses: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Legs (N, 4, 3) and d leg_i / dX_k (N, 4, 4, 3), in closed form."""
        legs = self.legs(poses)
        d_theta, d_psi = rotation_derivatives(poses[:, 2], poses[:, 3])
        n = len(poses)
        d_legs = np.zeros((n, 4, 4, 3))
        d_legs[:, :, 0, 0] = 1.0
        d_legs[:, :, 1, 2] = 1.0
        d_legs[:, :, 2, :] = np.einsum('nab,lb->nla', d_theta, self._platform)
        d_legs[:, :, 3, :] = np.einsum('nab,lb->nla', d_psi, self._platform)
        return legs, d_legs

    def jacobians(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """J_D = dPhi/dX (N, 4, 4) and J_I = dPhi/dq = diag(2 q_i) (N, 4, 4), at q = q(X)."""
        poses = as_poses(x)
        legs, d_legs = self._leg_derivatives(poses)
        j_d = -2.0 * np.einsum('nla,nlka->nlk', legs, d_legs)
        q = np.linalg.norm(legs, axis=-1)
        j_i = np.zeros_like(j_d)
        j_i[:, range(4), range(4)] = 2.0 * q
        return j_d, j_i

    def dq_dx(self, x: np.ndarray) -> np.ndarray:
        """dq/dX = -J_I^-1 J_D (N, 4, 4): row i is the gradient of q_i over X."""
        poses = as_poses(x)
        legs, d_legs = self._leg_derivatives(poses)
        q = np.linalg.norm(legs, axis=-1)
        return np.einsum('nla,nlka->nlk', legs, d_legs) / q[:, :, None]

    def indices(self, x: np.ndarray, *, screws: bool = True) -> Indices:
        """
        det_jd, det_jd_raw, the six Omega_ij, dominant pair, linear gap and q for N poses.

        screws=False leaves ots_w and ots_v as None, which saves a third of the time on large
        batches that only need the indices.
        """
        poses = as_poses(x)
        n = len(poses)
        out = {'pose': poses, 'q': np.empty((n, 4)), 'det_jd': np.empty(n),
               'det_jd_raw': np.empty(n), 'omega_deg': np.empty((n, 6)),
               'dominant_pair': np.empty((n, 2), dtype=np.int64), 'omega_min_deg': np.empty(n),
               'linear_gap': np.empty(n),
               'ots_w': np.empty((n, 4, 3)) if screws else None,
               'ots_v': np.empty((n, 4, 3)) if screws else None}
        for start in range(0, n, CHUNK):
            part = slice(start, min(start + CHUNK, n))
            for key, value in self._indices_block(poses[part], screws).items():
                out[key][part] = value
        return Indices(**out)

    def _indices_block(self, poses: np.ndarray, screws: bool) -> dict[str, np.ndarray]:
        x, z, theta, psi = poses.T
        with np.errstate(invalid='ignore', divide='ignore'):
            core = indices_core(np, self.single.base, self.single.plat, x, z, theta, psi,
                                _inverse_norm)
        omega = np.column_stack(core.omega_deg)
        dots = np.column_stack(core.dots)
        dominant = np.argmin(np.where(np.isnan(omega), np.inf, omega), axis=1)
        rows = np.arange(len(poses))
        pair_i, pair_j = _PAIR_I[dominant], _PAIR_J[dominant]
        sign = np.where(dots[rows, dominant] < 0.0, -1.0, 1.0)
        vx = np.column_stack([v[0] for v in core.v])                            # (N, 4)
        vz = np.column_stack([v[1] for v in core.v])
        gap = np.hypot(vx[rows, pair_i] - sign * vx[rows, pair_j],
                       vz[rows, pair_i] - sign * vz[rows, pair_j])
        block = {'q': np.column_stack(core.q), 'det_jd': core.det_jd,
                 'det_jd_raw': core.det_jd_raw, 'omega_deg': omega,
                 'dominant_pair': np.stack([pair_i + 1, pair_j + 1], axis=-1),
                 'omega_min_deg': omega[rows, dominant], 'linear_gap': gap}
        if screws:
            block['ots_w'] = np.stack([np.column_stack(wi) for wi in core.w], axis=1)
            block['ots_v'] = np.stack([vx, np.zeros_like(vx), vz], axis=-1)
        return block

    def forward(self, q: np.ndarray | typing.Sequence[float], core: str = 'python', *,
                check_strokes: bool = True) -> ForwardSolutions:
        """
        Every real assembly mode for actuator lengths q (see forward.py), with its indices.

        Bad q (NaN, non-positive, unreachable, past the strokes unless check_strokes is False)
        gives an empty result with a reason, never an exception. core 'compiled' runs the last
        Newton step and the solutions' indices in the C++ core (the same steps and closed form;
        ImportError when it is not built, ValueError for an unknown core).
        """
        res = forward_solve(self, np.asarray(q, dtype=float).reshape(-1)
                            if np.size(q) == 4 else np.full(4, np.nan), core, check_strokes)
        reason = res.reason or ('' if len(res.poses) else 'no real solution: q is unreachable')
        if len(res.poses) == 0:
            return ForwardSolutions(res.poses, np.zeros(0), np.zeros((0, 6)), np.zeros(0),
                                    np.zeros((0, 2), dtype=int), res.feasible, res.residual_m,
                                    res.complex_candidates, reason)
        if core == 'compiled':              # the same closed form in C++ (a few poses)
            ind = compiled_core(self.single.base, self.single.plat).indices_batch(res.poses)
            return ForwardSolutions(res.poses, ind['det_jd'], ind['omega_deg'],
                                    ind['omega_min_deg'], ind['dominant_pair'], res.feasible,
                                    res.residual_m, res.complex_candidates, reason)
        ind = self.indices(res.poses)
        return ForwardSolutions(res.poses, ind.det_jd, ind.omega_deg, ind.omega_min_deg,
                                ind.dominant_pair, res.feasible, res.residual_m,
                                res.complex_candidates, reason)

    def track(self, x: np.ndarray, q: np.ndarray, iterations: int = 6) -> np.ndarray:
        """Solve q(X) = q on the same assembly branch as x (Newton from x)."""
        pose = np.array(x, dtype=float)
        for _ in range(iterations):
            dq = self.inverse(pose)[0] - q
            if np.max(np.abs(dq)) < 1e-12:
                break
            a = self.dq_dx(pose)[0]
            if not np.isfinite(a).all() or abs(np.linalg.det(a)) < 1e-12:
                break
            pose = pose - np.linalg.solve(a, dq)
        return pose

    def classify(self, x: np.ndarray, **limits: float) -> list[Classification]:
        """Classification of each pose (see indices.classify for the tolerances)."""
        return classify(self.indices(x), **limits)

    def workspace_violations(self, x: np.ndarray) -> list[list[str]]:
        """For each pose, the workspace bounds or actuator strokes it breaks (empty: reachable)."""
        poses = as_poses(x)
        return [self.pose_violations(pose, q_row)
                for pose, q_row in zip(poses, self.inverse(poses))]

    def pose_violations(self, pose: typing.Sequence[float],
                        q: typing.Sequence[float]) -> list[str]:
        """List the bounds one pose (4,) with actuator lengths q (4,) breaks (empty: reachable)."""
        g = self.geometry
        # the common case first, in one expression (the monitor calls this twice per sample);
        # any NaN makes a comparison False and takes the itemised path below
        lo, hi = g.q_min, g.q_max
        if (len(pose) == 4 and len(q) == 4
                and g.z_min <= pose[1] < math.inf and abs(pose[0]) < math.inf
                and abs(pose[2]) <= g.theta_max and abs(pose[3]) <= g.psi_max
                and lo[0] <= q[0] <= hi[0] and lo[1] <= q[1] <= hi[1]
                and lo[2] <= q[2] <= hi[2] and lo[3] <= q[3] <= hi[3]):
            return []
        if not all(math.isfinite(v) for v in pose):
            return ['pose is not finite']
        broken: list[str] = []
        if pose[1] < g.z_min:
            broken.append(f'z_m {pose[1]:.4f} m below {g.z_min:.4f} m')
        if abs(pose[2]) > g.theta_max:
            broken.append(f'|theta| {math.degrees(abs(pose[2])):.2f} deg above '
                          f'{math.degrees(g.theta_max):.2f} deg')
        if abs(pose[3]) > g.psi_max:
            broken.append(f'|psi| {math.degrees(abs(pose[3])):.2f} deg above '
                          f'{math.degrees(g.psi_max):.2f} deg')
        for name, qi, lo, hi in zip(ACTUATORS, q, g.q_min, g.q_max):
            if not lo <= qi <= hi:
                broken.append(f'{name} {qi:.4f} m outside stroke [{lo:.3f}, {hi:.3f}] m')
        return broken

    def reachable(self, x: np.ndarray) -> np.ndarray:
        """Tell where the pose is inside the workspace bounds and the actuator strokes (N,)."""
        return np.array([not broken for broken in self.workspace_violations(x)])
