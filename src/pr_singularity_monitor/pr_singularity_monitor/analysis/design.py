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
Design check of one build: index fractions and the Omega pairs that stay below their limit.

How much of its reachable workspace each index judges unsafe, and every pair whose Omega_ij
stays below its limit over a whole locus (one coordinate fixed at a grid value: a slice of the
workspace), whether exactly 0 there by design (< 1e-6 deg) or merely small (e.g. 0.004 deg on
a nearly symmetric build). Over such a locus the paper's Omega rule stops the robot at every
pose.

A pair aligned over a whole slice while |det_jd| stays clearly above 0 is an AC locus of the
design (paper sec. 3.6), not a Type II singularity: such a pair cannot be judged with the
paper's Omega rule on that build (see docs/kinematics.md). Pure numpy, no ROS.
"""

from __future__ import annotations

import math
import typing

import numpy as np

from ..kinematics import PAIR_LABELS, Robot, TYPE2_DET_TOL

ALIGNED_DEG = 1e-6
"""Omega_ij below this over a whole slice: the pair is aligned there by design (exact)."""

MIN_SLICE_POSES = 10
"""A slice needs at least this many reachable grid poses to be called a locus."""

COORDS = (('x_m', 1.0), ('z_m', 1.0), ('theta_deg', math.degrees(1.0)),
          ('psi_deg', math.degrees(1.0)))


class Grid(typing.NamedTuple):
    """Axes of the scan (m, m, rad, rad); theta and psi axes include 0."""

    x: np.ndarray
    z: np.ndarray
    theta: np.ndarray
    psi: np.ndarray

    def describe(self) -> dict[str, typing.Any]:
        """Min, max and count of each axis, in m and deg."""
        out = {}
        for (name, scale), axis in zip(COORDS, self):
            out[name] = {'min': float(axis[0] * scale), 'max': float(axis[-1] * scale),
                         'points': len(axis)}
        return out


def default_grid(robot: Robot, points: tuple[int, int, int, int] = (25, 25, 13, 13)) -> Grid:
    """
    Make the scan grid of a build.

    x within ds +- the longest q42 (clipped to +-0.6 m), z from z_min to the longest q42,
    theta and psi over their bounds (odd counts, so 0 is on the grid).
    """
    g = robot.geometry
    reach = g.q_max[3]
    x = np.linspace(max(g.ds - reach, -0.6), min(g.ds + reach, 0.6), points[0])
    z = np.linspace(g.z_min, reach, points[1])
    theta = np.linspace(-g.theta_max, g.theta_max, points[2] | 1)
    psi = np.linspace(-g.psi_max, g.psi_max, points[3] | 1)
    return Grid(x, z, theta, psi)


def design_check(robot: Robot, omega_limit_deg: float, det_jd_limit: float,
                 grid: Grid | None = None,
                 pair_limits_deg: typing.Sequence[float] | None = None) -> dict[str, typing.Any]:
    """
    Report (JSON-ready) per-pair fractions below the limit and the loci a pair stays below it.

    pair_limits_deg: the six Omega limits (pairs 12 13 14 23 24 34, 0 = not judged); default
    omega_limit_deg for all six. A pair not judged is still reported where it is aligned
    exactly (< ALIGNED_DEG), with judged False.
    """
    grid = grid or default_grid(robot)
    limits = [float(v) for v in (pair_limits_deg or (omega_limit_deg,) * len(PAIR_LABELS))]
    mesh = np.stack(np.meshgrid(*grid, indexing='ij'), axis=-1).reshape(-1, 4)
    g = robot.geometry
    q = robot.inverse(mesh)
    ok = (np.all((q >= np.array(g.q_min)) & (q <= np.array(g.q_max)), axis=1)
          & (mesh[:, 1] >= g.z_min))
    poses = mesh[ok]
    report: dict[str, typing.Any] = {
        'geometry': g.name, 'grid': grid.describe(), 'grid_poses': len(mesh),
        'reachable_poses': len(poses), 'omega_limit_deg': omega_limit_deg,
        'omega_limits_deg': dict(zip(PAIR_LABELS, limits)),
        'det_jd_limit': det_jd_limit, 'det_jd_unit': 'm^2', 'pairs': {}, 'aligned_pairs': [],
    }
    if not len(poses):
        report['det_jd_fraction_below'] = None
        return report
    ind = robot.indices(poses, screws=False)
    det = np.abs(ind.det_jd)
    report['det_jd_fraction_below'] = float(np.mean(~(det >= det_jd_limit)))
    report['det_jd_abs_range'] = [float(np.nanmin(det)), float(np.nanmax(det))]
    for p, lab in enumerate(PAIR_LABELS):
        om = ind.omega_deg[:, p]
        report['pairs'][lab] = {
            'fraction_below': float(np.mean(~(om >= limits[p]))) if limits[p] else None,
            'omega_min_deg': float(np.nanmin(om)), 'judged': limits[p] > 0.0}
    report['aligned_pairs'] = _loci_below(grid, poses, ind.omega_deg, det, limits)
    return report


def _loci_below(grid: Grid, poses: np.ndarray, omega_deg: np.ndarray, det: np.ndarray,
                limits: typing.Sequence[float]) -> list[dict[str, typing.Any]]:
    """Every (pair, slice) whose Omega stays below max(limit, ALIGNED_DEG) at all its poses."""
    out = []
    for c, (name, scale) in enumerate(COORDS):
        for value in grid[c]:
            on = poses[:, c] == value
            if on.sum() < MIN_SLICE_POSES:
                continue
            for p, lab in enumerate(PAIR_LABELS):
                om = omega_deg[on, p]
                if not np.all(om < max(limits[p], ALIGNED_DEG)):
                    continue
                d = det[on]
                out.append({
                    'pair': lab, 'locus': f'{name} = {round(value * scale, 9):g}',
                    'poses': int(on.sum()), 'omega_max_deg': float(np.max(om)),
                    'limit_deg': limits[p], 'judged': limits[p] > 0.0,
                    'alignment': 'exact' if np.max(om) < ALIGNED_DEG else 'below_limit',
                    'det_jd_abs_min': float(np.min(d)), 'det_jd_abs_max': float(np.max(d)),
                    'kind': 'ac_locus' if np.min(d) > TYPE2_DET_TOL else 'touches_type2',
                })
    return out
