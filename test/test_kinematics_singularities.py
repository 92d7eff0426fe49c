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

"""Type II singularities and AC points found numerically, and the paper's published numbers."""

from __future__ import annotations

import math

import numpy as np
from pr_singularity_monitor.kinematics import (AC_OMEGA_TOL_DEG, Classification, Robot,
                                               TYPE2_DET_TOL)
from pr_singularity_monitor.paper import PUBLISHED_END_POSES
import pytest
from scipy.optimize import brentq


def published(name: str) -> np.ndarray:
    p = next(p for p in PUBLISHED_END_POSES if p.name == name)
    return np.array([p.x, p.z, math.radians(p.theta_deg), math.radians(p.psi_deg)])


def on_segment(a: np.ndarray, b: np.ndarray, s: float) -> np.ndarray:
    return a + s * (b - a)


@pytest.fixture(scope='module')
def type2_pose(robot: Robot) -> np.ndarray:
    """Return a pose with det_jd = 0, on the segment from the VT2 to the ACT1 end pose."""
    a, b = published('VT2'), published('ACT1')
    det = lambda s: float(robot.indices(on_segment(a, b, s)).det_jd[0])  # noqa: E731
    assert det(0.0) > 0 > det(1.0), 'the segment must cross det_jd = 0'
    s = brentq(det, 0.0, 1.0, xtol=1e-15, rtol=1e-15)
    return on_segment(a, b, s)


def test_type2_singularity_collapses_omega_and_linear_parts(robot: Robot,
                                                            type2_pose: np.ndarray) -> None:
    ind = robot.indices(type2_pose)
    assert abs(ind.det_jd[0]) < 1e-12
    assert abs(ind.det_jd_raw[0]) < 1e-10
    assert ind.omega_min_deg[0] < 1e-6
    assert ind.linear_gap[0] < 1e-6
    assert robot.classify(type2_pose) == [Classification.TYPE2]


def test_omega_falls_with_det_towards_the_singularity(robot: Robot,
                                                      type2_pose: np.ndarray) -> None:
    direction = published('VT2') - type2_pose
    dets, omegas = [], []
    for eps in (1e-1, 1e-2, 1e-3, 1e-4):
        ind = robot.indices(type2_pose + eps * direction)
        dets.append(abs(ind.det_jd[0]))
        omegas.append(ind.omega_min_deg[0])
    assert all(np.diff(dets) < 0) and all(np.diff(omegas) < 0)
    # Both vanish to first order: shrinking the distance 10x shrinks each about 10x.
    assert 5 < omegas[2] / omegas[3] < 20 and 5 < dets[2] / dets[3] < 20


def signed_omega34(robot: Robot, pose: np.ndarray) -> float:
    """Omega_3,4 with a sign: the two axes lie in the plane normal to (cos th, 0, -sin th)."""
    ind = robot.indices(pose)
    w3, w4 = ind.ots_w[0, 2], ind.ots_w[0, 3]
    normal = np.array([math.cos(pose[2]), 0.0, -math.sin(pose[2])])
    return float(np.cross(w3, w4) @ normal * np.sign(w3 @ w4))


def test_ac_point_has_zero_omega_but_clear_det(robot: Robot) -> None:
    base = published('ACT3')
    psi_line = lambda d: base + np.array([0, 0, 0, d])  # noqa: E731
    f = lambda d: signed_omega34(robot, psi_line(d))  # noqa: E731
    lo, hi = math.radians(-3.0), math.radians(3.0)
    assert f(lo) * f(hi) < 0, 'Omega_3,4 must change side along the psi line'
    pose = psi_line(brentq(f, lo, hi, xtol=1e-15))
    ind = robot.indices(pose)
    assert ind.omega_deg[0, 5] < 1e-8
    assert tuple(ind.dominant_pair[0]) == (3, 4)
    assert abs(ind.det_jd[0]) > 100 * TYPE2_DET_TOL
    assert ind.linear_gap[0] > 0.1
    assert robot.classify(pose) == [Classification.AC_POINT]


def test_classification_bands(robot: Robot) -> None:
    assert robot.classify(published('VT1')) == [Classification.REGULAR]
    assert robot.classify(published('VT2')) == [Classification.NEAR_TYPE2]
    assert robot.classify(published('VT1'), det_jd_limit=0.02) == [Classification.NEAR_TYPE2]
    assert robot.classify(published('VT1'), omega_limit_deg=3.0) == [Classification.NEAR_TYPE2]
    assert AC_OMEGA_TOL_DEG < 1.80


@pytest.mark.parametrize('name', ['VT1', 'VT2'])
def test_paper_table6_theoretical_values(robot: Robot, name: str) -> None:
    p = next(p for p in PUBLISHED_END_POSES if p.name == name)
    ind = robot.indices(published(name))
    assert tuple(ind.dominant_pair[0]) == (3, 4)
    assert ind.omega_deg[0, 5] == pytest.approx(p.omega34_deg, abs=0.1)
    assert ind.det_jd[0] == pytest.approx(p.det_jd, rel=0.05)
