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
Forward kinematics: every real assembly mode X for given actuator lengths q (paper sec. 3.3).

Method (no random search):
1. Subtracting limb 4's equation from limbs 1-3 leaves a_i x + c_i z = d_i, linear in (x, z)
   for given (theta, psi) (README). Consistency of the three (det [a c d] = 0) and limb 4's
   equation with (x, z) from Cramer's rule on rows 1, 2 give two equations in (theta, psi).
2. With t = tan(phi / 2), theta = phi + THETA_OFFSET, and u = tan(psi / 2) they are polynomials
   E1 (degree 6 x 6) and E2 (8 x 8), built exactly as coefficient arrays.
3. Hidden-variable resultant: the Sylvester matrix of E1, E2 in u is a 14 x 14 matrix polynomial
   S(t) of degree 8; its eigenvalues (block companion, 112 x 112) are the t of every solution.
   The offset THETA_OFFSET makes the leading coefficient S_8 invertible for generic q.
4. For each (near-)real t, the (near-)real roots u of E1(t, .); (x, z) by least squares;
   Newton on q(X) = q polishes every candidate; those that do not converge (spurious roots,
   e.g. where rows 1, 2 of the linear system are parallel) and duplicates are dropped.
"""

from __future__ import annotations

import functools
import importlib
import math
import typing

import numpy as np
from scipy.signal import convolve2d

from .closed_form import adjugate, leg_rows

THETA_OFFSET = 0.6180339887
"""theta = phi + offset (rad): moves the resultant's point at infinity off any special pose."""

REAL_TOL = 1e-6
"""|Im t| / (1 + |t|) below which an eigenvalue counts as real (for the complex count)."""

CANDIDATE_IMAG_TOL = 0.1
"""|Im| / (1 + |.|) up to which a root seeds a Newton candidate (multiple roots split)."""

LEAD_TOL = 1e-12
"""A coefficient of E1(t, .) below this times its largest one counts as 0 (lower degree)."""

NEWTON_ITERATIONS = 8
ACCEPT_RESIDUAL_M = 1e-9
"""A solution is returned only if max |q(X) - q| <= this (m)."""

_C = np.array([1.0, 0.0, -1.0])   # (1 - t^2)
_S = np.array([0.0, 2.0, 0.0])    # 2 t
_H = np.array([1.0, 0.0, 1.0])    # 1 + t^2


def _pmul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """
    Multiply two bivariate polynomials given as coefficient arrays [deg_t, deg_u].

    The product is their full 2-D convolution (scipy's compiled loop, no Python loop over terms).
    """
    return convolve2d(a, b)


def _padd(*terms: np.ndarray) -> np.ndarray:
    shape = (max(t.shape[0] for t in terms), max(t.shape[1] for t in terms))
    out = np.zeros(shape)
    for t in terms:
        out[:t.shape[0], :t.shape[1]] += t
    return out


class _Poly(typing.NamedTuple):
    e1: np.ndarray   # (7, 7)
    e2: np.ndarray   # (9, 9)


def _system(base: np.ndarray, platform: np.ndarray, ds: float, q: np.ndarray) -> _Poly:
    """E1, E2 as coefficient arrays in (t, u), homogenised by (1 + t^2)(1 + u^2) per degree."""
    c0, s0 = math.cos(THETA_OFFSET), math.sin(THETA_OFFSET)
    ct = c0 * _C - s0 * _S            # cos(phi + offset) * (1 + t^2)
    st = s0 * _C + c0 * _S            # sin(phi + offset) * (1 + t^2)
    o = np.outer
    zero = np.zeros((3, 3))
    rot = [[o(ct, _C), -o(ct, _S), o(st, _H)],
           [o(_H, _S), o(_H, _C), zero],
           [-o(st, _C), o(st, _S), o(ct, _H)]]
    h2 = o(_H, _H)
    rows = []
    for i in range(3):
        p, b = platform[i], base[i]
        rp = [sum(rot[r][k] * p[k] for k in range(3)) for r in range(3)]   # R p (homog.)
        a_i = 2.0 * ds * h2 + 2.0 * (rp[0] - b[0] * h2)
        c_i = 2.0 * (rp[2] - b[2] * h2)
        const = q[i] ** 2 - q[3] ** 2 + ds ** 2 - p @ p - b @ b
        d_i = const * h2 + 2.0 * sum(b[r] * rp[r] for r in range(3))
        rows.append((a_i, c_i, d_i))
    (a1, c1, d1), (a2, c2, d2), (a3, c3, d3) = rows
    m = _pmul
    e1 = _padd(m(a1, _padd(m(c2, d3), -m(c3, d2))), -m(c1, _padd(m(a2, d3), -m(a3, d2))),
               m(d1, _padd(m(a2, c3), -m(a3, c2))))
    den = _padd(m(a1, c2), -m(a2, c1))
    xn = _padd(m(d1, c2), -m(d2, c1))
    zn = _padd(m(a1, d2), -m(a2, d1))
    k = q[3] ** 2 - ds ** 2
    e2 = _padd(m(xn, xn), m(zn, zn), -2.0 * ds * m(xn, den), -k * m(den, den))
    return _Poly(e1, e2)


def _sylvester_pencil(e1: np.ndarray, e2: np.ndarray) -> list[np.ndarray]:
    """Coefficient matrices S_k (k = 0..deg_t) of the Sylvester matrix of e1, e2 in u."""
    m, n = e1.shape[1] - 1, e2.shape[1] - 1
    size = m + n
    deg_t = max(e1.shape[0], e2.shape[0]) - 1
    mats = np.zeros((deg_t + 1, size, size))
    # row r of e1's block holds e1 shifted by r, highest power of u first: [k, r, r + m - j]
    rows, j = np.arange(n)[:, None], np.arange(m + 1)[None, :]
    mats[:e1.shape[0], rows, rows + (m - j)] = e1[:, None, :]
    rows, j = np.arange(m)[:, None], np.arange(n + 1)[None, :]
    mats[:e2.shape[0], n + rows, rows + (n - j)] = e2[:, None, :]
    return list(mats)


def _balance_rows(mats: list[np.ndarray]) -> list[np.ndarray]:
    """
    Multiply each row by t^(d - its degree).

    So that the leading coefficient matrix holds every row's leading coefficients (generically
    invertible). Adds roots at t = 0 only.
    """
    stack = np.array(mats)                                   # (d + 1, n, n)
    d = stack.shape[0] - 1
    nonzero = np.any(stack != 0.0, axis=2)                   # (d + 1, n)
    degree = np.array([np.max(np.nonzero(nonzero[:, r])[0]) if nonzero[:, r].any() else d
                       for r in range(stack.shape[1])])
    out = np.zeros_like(stack)
    for r, deg in enumerate(degree):
        out[d - deg:, r, :] = stack[:deg + 1, r, :]
    return list(out)


def _eigen_t(mats: list[np.ndarray]) -> np.ndarray:
    """Finite eigenvalues t of the matrix polynomial sum S_k t^k (block companion)."""
    mats = _balance_rows(mats)
    lead = mats[-1]
    n, d = lead.shape[0], len(mats) - 1
    try:
        inv = np.linalg.inv(lead)
    except np.linalg.LinAlgError:
        return np.zeros(0, dtype=complex)
    comp = np.zeros((n * d, n * d))
    comp[:n * (d - 1), n:] = np.eye(n * (d - 1))
    for k in range(d):
        comp[n * (d - 1):, n * k:n * (k + 1)] = -inv @ mats[k]
    return np.linalg.eigvals(comp)


def _polyval_u(coeffs: np.ndarray, t: float) -> np.ndarray:
    """Coefficients in u (lowest power first) of the bivariate polynomial at fixed t."""
    powers = t ** np.arange(coeffs.shape[0])
    return powers @ coeffs


class ForwardResult(typing.NamedTuple):
    """Real forward-kinematics solutions for one q."""

    poses: np.ndarray          # (K, 4) x, z (m), theta, psi (rad), angles in (-pi, pi]
    feasible: np.ndarray       # (K,) inside the geometry's workspace bounds (z_min, angles)
    residual_m: np.ndarray     # (K,) max |q(X) - q| after polishing (m)
    complex_candidates: int    # non-real finite eigenvalues of the resultant (incl. spurious)
    reason: str                # why nothing could be solved ("" when the solve ran)


def _wrap(a: np.ndarray) -> np.ndarray:
    return (a + math.pi) % (2 * math.pi) - math.pi


CORES = ('python', 'compiled')


def solve(robot: typing.Any, q: np.ndarray, core: str = 'python',
          check_strokes: bool = True) -> ForwardResult:
    """
    All real solutions of eq. (15) for actuator lengths q (4,), metres.

    core: who runs the last step's Newton, numpy (python, the reference) or the compiled C++
    core (compiled: the same steps; ImportError when it is not built). check_strokes False
    solves also for q past the geometry's strokes (a planned reference past them).
    """
    if core not in CORES:
        raise ValueError(f"core must be one of {', '.join(CORES)}, got {core!r}")
    empty = np.zeros((0, 4))
    q = np.asarray(q, dtype=float)
    if q.shape != (4,) or not np.all(np.isfinite(q)):
        return ForwardResult(empty, np.zeros(0, bool), np.zeros(0), 0,
                             'q must be 4 finite lengths')
    if np.any(q <= 0):
        return ForwardResult(empty, np.zeros(0, bool), np.zeros(0), 0, 'lengths must be > 0')
    g = robot.geometry
    if check_strokes and (np.any(q < np.asarray(g.q_min)) or np.any(q > np.asarray(g.q_max))):
        return ForwardResult(empty, np.zeros(0, bool), np.zeros(0), 0,
                             'q is outside the actuator strokes')
    poly = _system(g.base_points, g.platform_points, g.ds, q)
    scale = max(np.max(np.abs(poly.e1)), 1e-300), max(np.max(np.abs(poly.e2)), 1e-300)
    e1, e2 = poly.e1 / scale[0], poly.e2 / scale[1]
    roots = _eigen_t(_sylvester_pencil(e1, e2))
    finite = roots[np.isfinite(roots)]
    imag = np.abs(finite.imag) / (1 + np.abs(finite))
    near_real = np.unique(np.round(finite[imag <= CANDIDATE_IMAG_TOL].real, 9))
    n_complex = int(np.sum(imag > REAL_TOL))
    theta, psi = _angle_candidates(e1, near_real)
    candidates = _xz(robot, theta, psi, q)
    poses, res = _polish(robot, candidates, q, core)
    feasible = _feasible(robot, poses)
    return ForwardResult(poses, feasible, res, n_complex, '')


def _angle_candidates(e1: np.ndarray, ts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """
    (theta, psi) seeds: for every t, the near-real roots u of E1(t, .), grouped by degree.

    Near-real roots count too: a multiple root (symmetric poses, e.g. psi = 0) splits into a
    small complex cluster numerically; Newton afterwards decides what is a solution. Where the
    leading coefficients in u vanish (E1 is odd in u on a build whose limbs 2 and 3 mirror each
    other, R2 = R3, beta_FB = beta_FC, beta_MB = beta_MC, q23 = q33), the polynomial has a lower
    degree and roots at u = infinity (psi = pi), which are seeds too.
    """
    if len(ts) == 0:
        return np.zeros(0), np.zeros(0)
    coeffs = (ts[:, None] ** np.arange(e1.shape[0])[None, :]) @ e1      # (T, deg_u + 1)
    significant = np.abs(coeffs) > LEAD_TOL * np.max(np.abs(coeffs), axis=1, keepdims=True)
    full = coeffs.shape[1] - 1
    degree = np.where(significant.any(axis=1), full - np.argmax(significant[:, ::-1], axis=1), -1)
    theta_t = THETA_OFFSET + 2 * np.arctan(ts)
    at_pi = (degree >= 0) & (degree < full)
    thetas, psis = [theta_t[at_pi]], [np.full(int(at_pi.sum()), math.pi)]
    for deg in np.unique(degree[degree >= 1]):
        rows = degree == deg
        c = coeffs[rows, :deg + 1]
        comp = np.zeros((len(c), deg, deg))
        comp[:, 1:, :-1] = np.eye(deg - 1)
        comp[:, :, -1] = -c[:, :deg] / c[:, deg:deg + 1]
        us = np.linalg.eigvals(comp)                                     # (T_deg, deg)
        keep = np.abs(us.imag) <= CANDIDATE_IMAG_TOL * (1 + np.abs(us))
        thetas.append(np.broadcast_to(theta_t[rows][:, None], us.shape)[keep])
        psis.append(2 * np.arctan(us.real[keep]))
    return np.concatenate(thetas), np.concatenate(psis)


def _xz(robot: typing.Any, theta: np.ndarray, psi: np.ndarray, q: np.ndarray) -> np.ndarray:
    """
    Return candidate poses (K, 4) for the given angles.

    (x, z) of the three linear equations by least squares. Where those cannot fix z (theta = 0
    makes every c_i vanish: the platform points stay in the plane z_M = 0), z comes from limb 4's
    circle instead, both signs.
    """
    from .rotation import rotation

    g = robot.geometry
    if len(theta) == 0:
        return np.zeros((0, 4))
    w = np.einsum('nab,lb->nla', rotation(theta, psi), g.platform_points[:3]) - g.base_points[:3]
    a = 2 * g.ds + 2 * w[..., 0]                                         # (K, 3)
    c = 2 * w[..., 2]
    d = q[:3] ** 2 - q[3] ** 2 + g.ds ** 2 - np.sum(w ** 2, axis=-1)
    saa, scc, sac = np.sum(a * a, 1), np.sum(c * c, 1), np.sum(a * c, 1)
    sad, scd = np.sum(a * d, 1), np.sum(c * d, 1)
    det = saa * scc - sac ** 2
    # sigma_min / sigma_max <= 1e-6
    degenerate = det <= 1e-12 * np.maximum((saa + scc) ** 2, 1e-300)
    with np.errstate(all='ignore'):
        x = np.where(degenerate, sad / saa, (scc * sad - sac * scd) / det)
        z = np.where(degenerate, 0.0, (saa * scd - sac * sad) / det)
    out = [np.column_stack([x, z, theta, psi])[~degenerate]]
    if np.any(degenerate):
        xd = x[degenerate]
        rad = q[3] ** 2 - (xd - g.ds) ** 2
        fits = rad >= 0
        zd = np.sqrt(np.where(fits, rad, 0.0))
        for sign in (1.0, -1.0):
            out.append(np.column_stack([xd, sign * zd, theta[degenerate], psi[degenerate]])[fits])
    return np.vstack(out)


def _polish(robot: typing.Any, candidates: np.ndarray, q: np.ndarray,
            core: str = 'python') -> tuple[np.ndarray, np.ndarray]:
    """Newton on q(X) = q for every candidate at once; keep converged, distinct solutions."""
    if len(candidates) == 0:
        return np.zeros((0, 4)), np.zeros(0)
    x = np.array(candidates, dtype=float)
    x[:, 2:] = _wrap(x[:, 2:])
    x = np.unique(np.round(x, 4), axis=0)          # seeds from clustered roots coincide
    if core == 'compiled':
        x, res = compiled_core(robot.single.base, robot.single.plat).polish(
            x, [float(v) for v in q], NEWTON_ITERATIONS)
    else:
        x, res = _newton(robot.single.base, robot.single.plat, x, q)
    return _distinct(x, res)


@functools.lru_cache(maxsize=16)
def _compiled_core(base: tuple, plat: tuple) -> typing.Any:
    module = importlib.import_module('pr_singularity_core')
    return module.Core(np.array(base, dtype=float), np.array(plat, dtype=float))


def compiled_core(base: typing.Sequence, plat: typing.Sequence) -> typing.Any:
    """Return the compiled core (pr_singularity_core.Core) of this geometry, made once."""
    return _compiled_core(tuple(map(tuple, base)), tuple(map(tuple, plat)))


def _newton(base: typing.Sequence, plat: typing.Sequence, x: np.ndarray,
            q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """
    Run Newton on every candidate in lockstep (the reference).

    Stops after NEWTON_ITERATIONS steps or when every residual is below 1e-13 (or not finite).
    """
    with np.errstate(all='ignore'):
        for _ in range(NEWTON_ITERATIONS + 1):
            # closed form, elementwise over the candidates: dq/dX rows, and the step
            # (dq/dX)^-1 dq from the adjugate (kinematics/closed_form.py)
            rows, qs = leg_rows(np, base, plat, x[:, 0], x[:, 1], x[:, 2], x[:, 3])
            dq = np.column_stack(qs) - q
            res = np.max(np.abs(dq), axis=1)
            if _ == NEWTON_ITERATIONS or np.all(~np.isfinite(res) | (res < 1e-13)):
                break
            det, cols = adjugate(rows)
            f = np.where(np.abs(det) > 1e-14, 1.0 / det, 0.0)[:, None] * dq   # (K, 4)
            step = sum(np.column_stack(cols[k]) * f[:, k:k + 1] for k in range(4))
            x = x - np.where(np.isfinite(step), step, 0.0)
    return x, res


def _distinct(x: np.ndarray, res: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Keep the converged candidates, angles wrapped, sorted, each solution once."""
    keep = np.isfinite(res) & (res <= ACCEPT_RESIDUAL_M)
    x, res = x[keep], res[keep]
    x[:, 2:] = _wrap(x[:, 2:])
    order = np.lexsort((x[:, 0], x[:, 1]))
    x, res = x[order], res[order]
    # duplicates: all pairwise differences at once (angles wrapped), keep the first of each
    d = x[:, None, :] - x[None, :, :]
    d[..., 2:] = _wrap(d[..., 2:])
    same = np.max(np.abs(d), axis=2) <= 1e-7
    first = ~np.any(np.tril(same, k=-1), axis=1)
    return x[first].reshape(-1, 4), res[first]


def _feasible(robot: typing.Any, poses: np.ndarray) -> np.ndarray:
    """
    Mark the poses inside the workspace bounds (z_min, |theta|, |psi|).

    q itself was checked against the strokes before solving, and every solution reproduces it to
    ACCEPT_RESIDUAL_M.
    """
    g = robot.geometry
    return ((poses[:, 1] >= g.z_min) & (np.abs(poses[:, 2]) <= g.theta_max)
            & (np.abs(poses[:, 3]) <= g.psi_max))
