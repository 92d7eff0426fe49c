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
An independent numpy port of the builders' online singularity indices (test oracle only).

Written from their C++ in Lab-Robotica-UPV/pr_4dof (commit ccc09bb), not from this project's
kinematics: it uses their parameter vector P = robot_config_params (R1 R2 R3 ds beta_FB beta_FC
Rm1 Rm2 Rm3 beta_MB beta_MC) and their formulas:
- leg components and universal-joint angles: PRModel::InverseKinematics,
  src/pr_lib/src/pr_model.cpp:4-41 (the atan2 arguments of Q(j,0), Q(j,1), Q(3,0));
- forward Jacobian dq/dX, row i = numerators of PRModel::ForwardJacobian over sqrt of limb i's
  radicand, src/pr_lib/src/pr_model.cpp:312-343; its determinant is their `for_jac_det`;
- OTS: the five equations of PRSingularity::EqOTS (src/pr_lib/src/pr_singularity.cpp:205-250),
  solved by Newton from their initial OTS (0, 0, 1, 0, 0, 1) of src/pr_bringup/config/sing.yaml,
  with the Jacobian of PRSingularity::EqOTSJacobian (pr_singularity.cpp:102-202) and the angle
  folding of PRSingularity::CalculateAngOts (pr_singularity.cpp:79-97).
Vectorised over N poses; X = (x_m, z_m, theta, psi) as in their code.
"""

from __future__ import annotations

import numpy as np

PAIRS = ((0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3))


def _trig(x: np.ndarray, p: np.ndarray) -> dict[str, np.ndarray]:
    x_m, z_m, th, ps = x.T
    return {'x': x_m, 'z': z_m, 'ct': np.cos(th), 'st': np.sin(th), 'cp': np.cos(ps),
            'sp': np.sin(ps), 'cfb': np.cos(p[4]), 'sfb': np.sin(p[4]), 'cfc': np.cos(p[5]),
            'sfc': np.sin(p[5]), 'cmb': np.cos(p[9]), 'smb': np.sin(p[9]),
            'cmc': np.cos(p[10]), 'smc': np.sin(p[10])}


def legs(x: np.ndarray, p: np.ndarray) -> np.ndarray:
    """Leg vectors of limbs 1-3 and 4 (N, 4, 3) as their InverseKinematics writes them."""
    t = _trig(x, p)
    r1, r2, r3, ds, rm1, rm2, rm3 = p[0], p[1], p[2], p[3], p[6], p[7], p[8]
    ct, st, cp, sp, xm, zm = t['ct'], t['st'], t['cp'], t['sp'], t['x'], t['z']
    # pr_model.cpp:15-16 (limb 1), 23-24 (limb 2), 32-33 (limb 3), 37-39 (limb 4): atan2
    # arguments are (leg_z, leg_x) / hypot and (hypot, -leg_y) / q.
    l1 = (xm + r1 - ct * cp * rm1, -sp * rm1, zm + cp * rm1 * st)
    l2 = (-(-t['cmb'] * cp * ct * rm2 + t['smb'] * ct * sp * rm2 + r2 * t['cfb'] - xm),
          cp * rm2 * t['smb'] + sp * rm2 * t['cmb'] - r2 * t['sfb'],
          zm - t['cmb'] * cp * rm2 * st + rm2 * st * sp * t['smb'])
    l3 = (t['cmc'] * cp * ct * rm3 + t['smc'] * ct * sp * rm3 - r3 * t['cfc'] + xm,
          -cp * rm3 * t['smc'] + sp * rm3 * t['cmc'] + r3 * t['sfc'],
          -(t['cmc'] * cp * rm3 * st + rm3 * st * sp * t['smc'] - zm))
    l4 = (xm - ds, np.zeros_like(xm), zm)
    return np.stack([np.stack(leg, axis=-1) for leg in (l1, l2, l3, l4)], axis=1)


def forward_jacobian(x: np.ndarray, p: np.ndarray) -> np.ndarray:
    """Their ForJ = dq/dX (N, 4, 4), pr_model.cpp:312-343."""
    t = _trig(x, p)
    r1, r2, r3, ds, rm1, rm2, rm3 = p[0], p[1], p[2], p[3], p[6], p[7], p[8]
    ct, st, cp, sp, xm, zm = t['ct'], t['st'], t['cp'], t['sp'], t['x'], t['z']
    cfb, sfb, cfc, sfc = t['cfb'], t['sfb'], t['cfc'], t['sfc']
    cmb, smb, cmc, smc = t['cmb'], t['smb'], t['cmc'], t['smc']
    q = np.linalg.norm(legs(x, p), axis=-1)
    zero = np.zeros_like(xm)
    rows = [
        (-(ct * cp * rm1 - r1 - xm), zm + st * cp * rm1,
         cp * rm1 * (ct * zm + st * r1 + st * xm), sp * rm1 * (ct * r1 + ct * xm - st * zm)),
        (-(-ct * cp * rm2 * cmb + ct * sp * rm2 * smb + r2 * cfb - xm),
         zm - st * cp * rm2 * cmb + st * sp * rm2 * smb,
         rm2 * (-st * sp * cfb * smb * r2 + st * cp * cfb * cmb * r2 + ct * sp * smb * zm
                - ct * cp * cmb * zm + st * sp * smb * xm - st * cp * cmb * xm),
         rm2 * (ct * sp * cfb * cmb * r2 + ct * cp * cfb * smb * r2 - ct * sp * cmb * xm
                - ct * cp * smb * xm + st * sp * cmb * zm + st * cp * smb * zm
                + sp * smb * sfb * r2 - cp * cmb * sfb * r2)),
        (ct * sp * rm3 * smc + ct * cp * rm3 * cmc - r3 * cfc + xm,
         -(st * sp * rm3 * smc + st * cp * rm3 * cmc - zm),
         -rm3 * (-st * sp * smc * cfc * r3 - st * cp * cfc * cmc * r3 + ct * sp * smc * zm
                 + ct * cp * cmc * zm + st * sp * smc * xm + st * cp * cmc * xm),
         rm3 * (ct * sp * cfc * cmc * r3 - ct * cp * smc * cfc * r3 - ct * sp * cmc * xm
                + ct * cp * smc * xm + st * sp * cmc * zm - st * cp * smc * zm
                + sp * smc * sfc * r3 + cp * cmc * sfc * r3)),
        (-(ds - xm), zm, zero, zero),
    ]
    return np.stack([np.stack(r, axis=-1) / q[:, i, None] for i, r in enumerate(rows)], axis=1)


def _joint_angles(x: np.ndarray, p: np.ndarray) -> np.ndarray:
    """
    Return the (N, 4, 2) joint angles.

    q_j1 = atan2(leg_z, leg_x), q_j2 = atan2(hypot(leg_x, leg_z), -leg_y) for limbs 1-3
    (pr_model.cpp:14-33) and q41 = atan2(ds - x, z) for limb 4 (pr_model.cpp:39).
    """
    lg = legs(x, p)
    out = np.empty(lg.shape[:2] + (2,))
    out[:, :3, 0] = np.arctan2(lg[:, :3, 2], lg[:, :3, 0])
    out[:, :3, 1] = np.arctan2(np.hypot(lg[:, :3, 0], lg[:, :3, 2]), -lg[:, :3, 1])
    out[:, 3, 0] = np.arctan2(p[3] - x[:, 0], x[:, 1])
    out[:, 3, 1] = 0.0
    return out


def _reciprocity_rows(x: np.ndarray, p: np.ndarray) -> np.ndarray:
    """
    Return (N, 4, 5): coefficients of (wx, wy, wz, vx, vz) in limb j's EqOTS equation.

    From pr_singularity.cpp:229-249; the same as the rows of EqOTSJacobian, 119-194.
    """
    qa = _joint_angles(x, p)
    th, ps = x[:, 2], x[:, 3]
    ct, st, cp, sp = np.cos(th), np.sin(th), np.cos(ps), np.sin(ps)
    rm1, rm2, rm3 = p[6], p[7], p[8]
    cmd, smd, cmi, smi = np.cos(p[9]), np.sin(p[9]), np.cos(p[10]), np.sin(p[10])
    s11, c11, s12, c12 = np.sin(qa[:, 0, 0]), np.cos(qa[:, 0, 0]), np.sin(qa[:, 0, 1]), \
        np.cos(qa[:, 0, 1])
    s21, c21, s22, c22 = np.sin(qa[:, 1, 0]), np.cos(qa[:, 1, 0]), np.sin(qa[:, 1, 1]), \
        np.cos(qa[:, 1, 1])
    s31, c31, s32, c32 = np.sin(qa[:, 2, 0]), np.cos(qa[:, 2, 0]), np.sin(qa[:, 2, 1]), \
        np.cos(qa[:, 2, 1])
    s41, c41 = np.sin(qa[:, 3, 0]), np.cos(qa[:, 3, 0])
    zero = np.zeros_like(th)
    limb1 = (-rm1 * (s11 * s12 * sp - st * c12 * cp),
             s12 * cp * rm1 * (s11 * ct + st * c11),
             rm1 * (ct * c12 * cp + c11 * s12 * sp),
             c11 * s12, s11 * s12)
    limb2 = (-rm2 * (cp * st * cmd * c22 - cp * s21 * smd * s22 - sp * st * smd * c22
                     - sp * s21 * cmd * s22),
             -s22 * rm2 * (cp * ct * s21 * cmd + cp * st * cmd * c21 - sp * ct * s21 * smd
                           - sp * st * smd * c21),
             -rm2 * (cp * ct * cmd * c22 + cp * smd * c21 * s22 - sp * ct * smd * c22
                     + sp * cmd * c21 * s22),
             c21 * s22, s21 * s22)
    limb3 = (-rm3 * (cp * st * cmi * c32 + cp * s31 * smi * s32 + sp * st * smi * c32
                     - sp * s31 * cmi * s32),
             -s32 * rm3 * (cp * ct * s31 * cmi + cp * st * cmi * c31 + sp * ct * s31 * smi
                           + sp * st * smi * c31),
             -rm3 * (cp * ct * cmi * c32 - cp * smi * c31 * s32 + sp * ct * smi * c32
                     + sp * cmi * c31 * s32),
             c31 * s32, s31 * s32)
    limb4 = (zero, zero, zero, -s41, c41)
    return np.stack([np.stack(r, axis=-1) for r in (limb1, limb2, limb3, limb4)], axis=1)


def ots(x: np.ndarray, p: np.ndarray, iterations: int = 60,
        tol: float = 1e-14) -> tuple[np.ndarray, np.ndarray]:
    """
    (N, 4, 5) OTS (wx, wy, wz, vx, vz) of each actuator (op = 1..4), and (N, 4) converged.

    Op i locks the other three actuators: their three EqOTS rows, wx - tan(theta) wz = 0 and
    |w|^2 = 1, solved by Newton from their initial OTS as CalculateAngOts does
    (pr_singularity.cpp:28-77), run here to a tighter tolerance than their 1e-7.
    """
    rows = _reciprocity_rows(x, p)
    n = len(x)
    tan = np.tan(x[:, 2])
    sol = np.zeros((n, 4, 5))
    converged = np.zeros((n, 4), dtype=bool)
    for op in range(4):
        others = [j for j in range(4) if j != op]
        a = rows[:, others, :]                                    # (N, 3, 5)
        u = np.tile(np.array([0.0, 0.0, 1.0, 0.0, 1.0]), (n, 1))  # sing.yaml initial_ots
        for _ in range(iterations):
            f = np.concatenate([np.einsum('nij,nj->ni', a, u),
                                (u[:, 0] - tan * u[:, 2])[:, None],
                                (np.sum(u[:, :3] ** 2, axis=1) - 1.0)[:, None]], axis=1)
            jac = np.zeros((n, 5, 5))
            jac[:, :3, :] = a
            jac[:, 3, 0] = 1.0
            jac[:, 3, 2] = -tan
            jac[:, 4, :3] = 2.0 * u[:, :3]
            # pinv = the inverse where Eigen's LU solve works; it also steps off a singular
            # start (their initial OTS at psi = 0 on a symmetric build)
            u = u - np.einsum('nij,nj->ni', np.linalg.pinv(jac), f)
        f = np.concatenate([np.einsum('nij,nj->ni', a, u), (u[:, 0] - tan * u[:, 2])[:, None],
                            (np.sum(u[:, :3] ** 2, axis=1) - 1.0)[:, None]], axis=1)
        converged[:, op] = np.max(np.abs(f), axis=1) < 1e-10
        sol[:, op] = u
    return sol, converged


def ang_ots_deg(x: np.ndarray, p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """
    Return (N, 6) their angles between OTS axes, and (N,) whether all four OTS converged.

    The angles are in pair order 12 13 14 23 24 34 (deg), folded to [0, 90]
    (pr_singularity.cpp:83-97).
    """
    sol, converged = ots(x, p)
    w = sol[..., :3]
    out = np.empty((len(x), 6))
    for k, (i, j) in enumerate(PAIRS):
        cos = np.sum(w[:, i] * w[:, j], axis=1) / (
            np.linalg.norm(w[:, i], axis=1) * np.linalg.norm(w[:, j], axis=1))
        ang = np.degrees(np.arccos(np.clip(cos, -1.0, 1.0)))
        out[:, k] = np.where(ang > 90.0, 180.0 - ang, ang)
    return out, converged.all(axis=1)


def forward_newton(q: np.ndarray, p: np.ndarray, seeds: np.ndarray, iterations: int = 60,
                   max_step: float = 0.3) -> np.ndarray:
    """
    Distinct solutions X (K, 4) of |legs(X)| = q by damped Newton from every seed (S, 4).

    An oracle for the complete forward kinematics, independent of this project's: their
    InverseKinematics legs and their ForwardJacobian dq/dX only. Steps are capped at max_step
    (m, rad) so that far seeds do not jump across branches; a solution counts when it matches
    q to 1e-11 m; angles wrapped to (-pi, pi].
    """
    x = np.array(seeds, dtype=float)
    with np.errstate(all='ignore'):
        for _ in range(iterations):
            dq = np.linalg.norm(legs(x, p), axis=-1) - q
            jac = forward_jacobian(x, p)
            ok = np.isfinite(jac).all(axis=(1, 2)) & (np.abs(np.linalg.det(jac)) > 1e-14)
            step = np.zeros_like(x)
            step[ok] = np.linalg.solve(jac[ok], dq[ok][..., None])[..., 0]
            norm = np.max(np.abs(step), axis=1, keepdims=True)
            x = x - step * np.minimum(1.0, max_step / np.maximum(norm, 1e-300))
        res = np.max(np.abs(np.linalg.norm(legs(x, p), axis=-1) - q), axis=1)
    x = x[np.isfinite(res) & (res < 1e-11)]
    x[:, 2:] = (x[:, 2:] + np.pi) % (2 * np.pi) - np.pi
    out: list[np.ndarray] = []
    for pose in x:
        if all(_distance(pose, o) > 1e-6 for o in out):
            out.append(pose)
    return np.array(out).reshape(-1, 4)


def _distance(a: np.ndarray, b: np.ndarray) -> float:
    d = a - b
    d[2:] = (d[2:] + np.pi) % (2 * np.pi) - np.pi
    return float(np.max(np.abs(d)))
