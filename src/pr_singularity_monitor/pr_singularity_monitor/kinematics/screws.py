"""Output Twist Screws of the four actuators and the Omega_ij indices (paper secs. 2.3, 3.2).

With every actuator but i locked, eq. (6) (zero reciprocal product with the locked actuators'
TWS, eq. (17)) together with v_y = 0 and eq. (20) says that the platform velocity X_dot_i spans
the null space of dq/dX with row i removed. Column i of adj(dq/dX) spans that null space (the
adjugate satisfies A adj(A) = det(A) I), and it stays defined at a singularity, so no nonlinear
solve is needed. The OTS is the twist (w; v_Om) of X_dot_i at O_m, normalised so |w| = 1
(eq. (18)).
"""

from __future__ import annotations

import typing

import numpy as np

from .rotation import angular_velocity

PAIRS: tuple[tuple[int, int], ...] = ((0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3))
"""Limb pairs (0-based) in the order (1,2), (1,3), (1,4), (2,3), (2,4), (3,4)."""

PAIR_LABELS: tuple[str, ...] = tuple(f"{i + 1}{j + 1}" for i, j in PAIRS)

_I_IDX = np.array([i for i, _ in PAIRS])
_J_IDX = np.array([j for _, j in PAIRS])

def adjugate(a: np.ndarray) -> np.ndarray:
    """Adjugate of a stack of 4x4 matrices (N, 4, 4) by Laplace expansion in 2x2 minors
    (exact at det = 0; elementwise over N, no per-pose loop)."""
    (a00, a01, a02, a03), (a10, a11, a12, a13), (a20, a21, a22, a23), (a30, a31, a32, a33) = (
        np.moveaxis(a, (1, 2), (0, 1)))
    s0, s1, s2 = a00 * a11 - a10 * a01, a00 * a12 - a10 * a02, a00 * a13 - a10 * a03
    s3, s4, s5 = a01 * a12 - a11 * a02, a01 * a13 - a11 * a03, a02 * a13 - a12 * a03
    c5, c4, c3 = a22 * a33 - a32 * a23, a21 * a33 - a31 * a23, a21 * a32 - a31 * a22
    c2, c1, c0 = a20 * a33 - a30 * a23, a20 * a32 - a30 * a22, a20 * a31 - a30 * a21
    adj = np.array([
        [a11 * c5 - a12 * c4 + a13 * c3, -a01 * c5 + a02 * c4 - a03 * c3,
         a31 * s5 - a32 * s4 + a33 * s3, -a21 * s5 + a22 * s4 - a23 * s3],
        [-a10 * c5 + a12 * c2 - a13 * c1, a00 * c5 - a02 * c2 + a03 * c1,
         -a30 * s5 + a32 * s2 - a33 * s1, a20 * s5 - a22 * s2 + a23 * s1],
        [a10 * c4 - a11 * c2 + a13 * c0, -a00 * c4 + a01 * c2 - a03 * c0,
         a30 * s4 - a31 * s2 + a33 * s0, -a20 * s4 + a21 * s2 - a23 * s0],
        [-a10 * c3 + a11 * c1 - a12 * c0, a00 * c3 - a01 * c1 + a02 * c0,
         -a30 * s3 + a31 * s1 - a32 * s0, a20 * s3 - a21 * s1 + a22 * s0],
    ])
    return np.moveaxis(adj, (0, 1), (1, 2))


class OutputTwists(typing.NamedTuple):
    """The four normalised OTSs at O_m for N poses."""

    x_dot: np.ndarray  # (N, 4, 4): column-wise X_dot_i = adj(dq/dX)[:, i], row i of this array
    w: np.ndarray      # (N, 4, 3): unit instantaneous screw axes mu_w (rad/s per unit rate)
    v: np.ndarray      # (N, 4, 3): linear parts mu_v* = v_Om / |w| (m per rad)


def output_twists(theta: np.ndarray, dq_dx: np.ndarray) -> OutputTwists:
    """Normalised OTSs for poses with pitch angles theta (N,) and Jacobians dq/dX (N, 4, 4).

    A twist whose angular part vanishes (a pure translation) has no screw axis; its w and v are
    NaN so that any index built from it reads as unknown, never as safe.
    """
    x_dot = np.swapaxes(adjugate(dq_dx), -1, -2)            # row i = X_dot_i
    th = theta[:, None]
    w_raw = angular_velocity(th, x_dot[..., 2], x_dot[..., 3])
    v_raw = np.stack([x_dot[..., 0], np.zeros_like(x_dot[..., 0]), x_dot[..., 1]], axis=-1)
    norm = np.linalg.norm(w_raw, axis=-1, keepdims=True)
    scale = np.linalg.norm(x_dot, axis=-1, keepdims=True)
    degenerate = norm <= 1e-12 * np.maximum(scale, 1e-300)
    with np.errstate(invalid="ignore", divide="ignore"):
        inv = np.where(degenerate, np.nan, 1.0 / norm)
    return OutputTwists(x_dot, w_raw * inv, v_raw * inv)


class OmegaIndices(typing.NamedTuple):
    """Omega_ij, dominant pair and linear gap for N poses."""

    omega_deg: np.ndarray      # (N, 6) acute angle between screw axes, degrees, in PAIRS order
    dominant: np.ndarray       # (N,) index into PAIRS of the smallest Omega
    dominant_pair: np.ndarray  # (N, 2) 1-based limbs of that pair
    linear_gap: np.ndarray     # (N,) |v*_i - s v*_j| of the dominant pair, s = sign(w_i . w_j)


def omega_indices(twists: OutputTwists) -> OmegaIndices:
    """Omega_ij = angle between the OTS axes of limbs i and j, in [0, 90] degrees.

    The angle is taken as atan2(|w_i x w_j|, |w_i . w_j|), which equals arccos(|w_i . w_j|) but
    keeps full precision near 0 where arccos does not.
    """
    wi, wj = twists.w[:, _I_IDX], twists.w[:, _J_IDX]
    dot = np.einsum("npk,npk->np", wi, wj)
    cross = np.linalg.norm(np.cross(wi, wj), axis=-1)
    omega = np.degrees(np.arctan2(cross, np.abs(dot)))
    filled = np.where(np.isnan(omega), np.inf, omega)
    dominant = np.argmin(filled, axis=1)
    rows = np.arange(omega.shape[0])
    pair_i, pair_j = _I_IDX[dominant], _J_IDX[dominant]
    sign = np.where(dot[rows, dominant] < 0.0, -1.0, 1.0)
    gap = np.linalg.norm(twists.v[rows, pair_i] - sign[:, None] * twists.v[rows, pair_j], axis=-1)
    dominant_pair = np.stack([pair_i + 1, pair_j + 1], axis=-1)
    return OmegaIndices(omega, dominant, dominant_pair, gap)
