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
The compiled core (pr_singularity_core, C++) against the Python reference it was ported from.

Tolerances (the issue's): det_jd relative <= 1e-12 (plus 1e-15 absolute: the rounding floor of
its O(1) terms, for poses where det_jd itself is ~0), each Omega <= 1e-10 deg, dominant pair
equal. Over >= 100,000 random poses of every geometry file in the repository and of other
builds, every configuration that import-geometry reads from a builders' config_params file
(ds = 0 included), through the batch entry point against the vectorised reference, and on
a subset through the per-sample calls the monitor makes (monitoring/arithmetic.py: indices,
track, escape_q, pose conversion, approach) against the plain-float reference; then edge cases
(NaN, infinities, singular poses, poses out of the strokes, absurd lengths) and whole monitor
sequences through MonitorCore with each core: the same statuses and stops.
"""

from __future__ import annotations

import dataclasses
import math
import os
import pathlib
import typing

import numpy as np
from pr_singularity_monitor.kinematics import Geometry, Robot
from pr_singularity_monitor.kinematics.single import SinglePose
from pr_singularity_monitor.monitoring.approach import ApproachConfig
from pr_singularity_monitor.monitoring.arithmetic import (arithmetic, CompiledArithmetic,
                                                          PythonArithmetic)
from pr_singularity_monitor.monitoring.pose_input import InputError, Transform
import pytest

REPO = pathlib.Path(__file__).resolve().parents[1]
N_POSES = 100_000
N_SINGLE = 1_500
DET_REL, DET_FLOOR, OMEGA_DEG = 1e-12, 1e-15, 1e-10


def _repo_geometries() -> list[tuple[str, Geometry]]:
    """Every geometry file in the repository (a YAML with base and platform sections)."""
    out = []
    for path in sorted(REPO.rglob('*.y*ml')):
        if any(part in ('build', 'install', '.venv', 'log') for part in path.parts):
            continue
        text = path.read_text(errors='replace')
        if 'base:' not in text or 'platform:' not in text or 'Rm1' not in text:
            continue
        out.append((str(path.relative_to(REPO)), Geometry.from_yaml(path)))
    return out


def _imported_geometries() -> list[tuple[str, Geometry]]:
    """
    Import every configuration of the builders' config_params files in the repository.

    Also of $PR4DOF_CONFIG_PARAMS; through the import-geometry path (importers/pr4dof_config.py).
    """
    from pr_singularity_monitor.importers import pr4dof_config

    files = [p for p in sorted(REPO.rglob('*config_params*.y*ml'))
             if not any(part in ('build', 'install', '.venv', 'log') for part in p.parts)]
    if os.environ.get('PR4DOF_CONFIG_PARAMS'):
        files.append(pathlib.Path(os.environ['PR4DOF_CONFIG_PARAMS']))
    out = []
    for path in files:
        data = pr4dof_config.read_config_file(path)
        for robot, numbers in pr4dof_config.robots(data).items():
            out += [(f'imported {path.name} {robot} {n}',
                     pr4dof_config.import_geometry(path, robot, n)) for n in numbers]
    return out


def _points(geometry: Geometry, ds: float | None = None) -> tuple[np.ndarray, np.ndarray]:
    if ds is not None:
        geometry = dataclasses.replace(geometry, ds=ds)     # ds = 0: D0 at O_f
    return geometry.base_points, geometry.platform_points


def _other_build(seed: int) -> Geometry:
    """Make a build of the same architecture with every Table 1 parameter moved by up to 20 %."""
    rng = np.random.default_rng(seed)
    g = Geometry.default()
    changed = {f.name: getattr(g, f.name) * rng.uniform(0.8, 1.2)
               for f in dataclasses.fields(g)
               if f.name in ('R1', 'R2', 'R3', 'beta_FB', 'beta_FC', 'ds', 'Rm1', 'Rm2', 'Rm3',
                             'beta_MB', 'beta_MC')}
    return dataclasses.replace(g, name=f'other-{seed}', **changed)


REPO_GEOMETRIES = _repo_geometries()
BUILDS = [(name, *_points(g)) for name, g in REPO_GEOMETRIES]
IMPORTED = _imported_geometries()
BUILDS += [(name, *_points(g)) for name, g in IMPORTED]
BUILDS += [('table1 with ds = 0', *_points(Geometry.default(), ds=0.0))]
BUILDS += [(f'other build {s}', *_points(_other_build(s))) for s in (1, 2)]
BUILDS += [('other build 3 with ds = 0', *_points(_other_build(3), ds=0.0))]


def test_the_shipped_and_imported_geometries_are_among_the_builds():
    assert any(name.endswith('kinematics/geometry.yaml') for name, _ in REPO_GEOMETRIES)
    assert len(IMPORTED) >= 7
    assert any(g.ds == 0.0 for _, g in IMPORTED)


def _reference_batch(base: np.ndarray, plat: np.ndarray, poses: np.ndarray) -> dict:
    """Compute the vectorised reference (Robot.indices' block) for any attachment points."""
    robot = Robot.__new__(Robot)            # Robot.indices needs only the points
    robot.single = SinglePose(base, plat)
    return robot._indices_block(poses, screws=False)


def _random_poses(n: int, seed: int) -> np.ndarray:
    """
    Draw poses over a range wider than the workspace.

    Inside, near singularities, out of the strokes, upside down.
    """
    rng = np.random.default_rng(seed)
    return np.column_stack([rng.uniform(-0.5, 0.5, n), rng.uniform(0.05, 1.3, n),
                            rng.uniform(-1.6, 1.6, n), rng.uniform(-3.2, 3.2, n)])


def _assert_indices_equal(ref: typing.Any, got: dict, where: str) -> None:
    det_ref, det = np.asarray(ref['det_jd']), got['det_jd']
    bad = ~(np.abs(det - det_ref) <= DET_REL * np.abs(det_ref) + DET_FLOOR)
    bad &= ~(np.isnan(det) & np.isnan(det_ref))
    assert not bad.any(), f'{where}: det_jd differs at {np.flatnonzero(bad)[:5]}'
    raw_ref = np.asarray(ref['det_jd_raw'])
    assert np.allclose(got['det_jd_raw'], raw_ref, rtol=DET_REL, atol=16 * DET_FLOOR,
                       equal_nan=True), where
    om_ref, om = np.asarray(ref['omega_deg']), got['omega_deg']
    same_nan = np.isnan(om) == np.isnan(om_ref)
    assert same_nan.all(), f'{where}: NaN Omega at different poses'
    worst = np.nanmax(np.abs(om - om_ref)) if np.isfinite(om_ref).any() else 0.0
    assert worst <= OMEGA_DEG, f'{where}: Omega differs by {worst} deg'
    assert np.array_equal(got['dominant_pair'], ref['dominant_pair']), \
        f'{where}: dominant pair differs'
    # leg lengths: sums of squares of O(1 m) terms, each with its sin/cos rounding (numpy's
    # SIMD loops differ by CPU): relative 1e-12 with DET_FLOOR's absolute floor, as for det_jd
    assert np.allclose(got['q'], ref['q'], rtol=1e-12, atol=DET_FLOOR, equal_nan=True), where
    assert np.allclose(got['linear_gap'], ref['linear_gap'], rtol=1e-12, atol=1e-12,
                       equal_nan=True), where


@pytest.mark.parametrize(('name', 'base', 'plat'), BUILDS, ids=[b[0] for b in BUILDS])
def test_batch_equals_reference_on_100k_random_poses(name, base, plat):
    poses = _random_poses(N_POSES, seed=len(name))
    compiled = arithmetic('compiled', base, plat)
    got = compiled._core.indices_batch(poses)
    with np.errstate(all='ignore'):
        ref = _reference_batch(base, plat, poses)
    _assert_indices_equal(ref, got, name)
    near = np.abs(ref['det_jd']) < 0.015
    assert near.sum() > 100, 'the random poses reach near-singular ones'


def _single_tuple(ind: typing.Any) -> dict:
    return {'det_jd': ind.det_jd, 'det_jd_raw': ind.det_jd_raw, 'omega_deg': ind.omega_deg,
            'dominant_pair': ind.dominant_pair, 'q': ind.q, 'linear_gap': ind.linear_gap}


def _stack(rows: list[dict]) -> dict:
    return {k: np.array([r[k] for r in rows], dtype=float) for k in rows[0]}


def _close(a: typing.Sequence[float], b: typing.Sequence[float], rel: float,
           absolute: float) -> bool:
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    with np.errstate(invalid='ignore'):
        return bool(np.all((np.abs(a - b) <= rel * np.abs(b) + absolute)
                           | (np.isnan(a) & np.isnan(b)) | (a == b)))


@pytest.mark.parametrize(('name', 'base', 'plat'), BUILDS, ids=[b[0] for b in BUILDS])
def test_per_sample_calls_equal_reference(name, base, plat):
    """Compare indices (with its screws), track and escape_q as MonitorCore calls them."""
    py, cc = PythonArithmetic(base, plat, *[Transform.identity()] * 2), \
        CompiledArithmetic(base, plat, *[Transform.identity()] * 2)
    poses = _random_poses(N_SINGLE, seed=7 + len(name)).tolist()
    rng = np.random.default_rng(3)
    ref_rows, got_rows = [], []
    for x in poses:
        a, b = py.indices(*x), cc.indices(*x)
        ref_rows.append(_single_tuple(a))
        got_rows.append(_single_tuple(b))
        assert _close(np.ravel(b.w), np.ravel(a.w), 1e-12, 1e-12), x
        assert _close(np.ravel(b.v), np.ravel(a.v), 1e-12, 1e-12), x
        e_ref = py.escape_q(tuple(x), 0.015, 1.8, a)
        e_got = cc.escape_q(tuple(x), 0.015, 1.8, b)
        assert _close(e_got, e_ref, 1e-9, 1e-9), (x, e_ref, e_got)
        # track: from a start up to 2 mm / 0.5 deg off, to the lengths of x
        start = tuple(v + d for v, d in zip(x, rng.normal(0, [2e-3, 2e-3, 0.009, 0.009])))
        q = a.q
        for iterations in (8, 50):
            t_ref, t_got = py.track(start, q, iterations), cc.track(start, q, iterations)
            assert t_got.iterations == t_ref.iterations, (x, start)
            assert _close(t_got.pose, t_ref.pose, 1e-12, 1e-12), (x, start)
            assert _close([t_got.residual_m], [t_ref.residual_m], 1e-6, 1e-15), (x, start)
            assert (t_got.linear_step is None) == (t_ref.linear_step is None)
            if t_ref.linear_step is not None:
                assert _close(t_got.linear_step, t_ref.linear_step, 1e-12, 1e-13)
    _assert_indices_equal(_stack(ref_rows), _stack(got_rows), name)


NAN, INF = math.nan, math.inf
EDGE_POSES = [
    (NAN, 0.7, 0.0, 0.0), (0.0, NAN, 0.0, 0.0), (0.0, 0.7, NAN, 0.0), (0.0, 0.7, 0.0, NAN),
    (INF, 0.7, 0.0, 0.0), (0.0, -INF, 0.0, 0.0), (0.0, 0.7, INF, 0.0),
    (1e300, 0.7, 0.0, 0.0), (0.0, 1e-300, 0.0, 0.0), (0.0, 0.0, 0.0, 0.0),
    (5.0, 9.0, 3.0, -3.0),                      # far out of every stroke
    (0.0, 0.7, math.pi / 2, 0.0), (0.0, 0.7, 0.0, math.pi / 2), (0.0, 0.7, 0.0, math.pi),
    (-0.4, 0.0, 0.0, 0.0),                      # platform point on a base point (q = 0)
]


def _singular_poses(py: PythonArithmetic, count: int = 20) -> list[tuple]:
    """Poses where det_jd changes sign (bisected to |det_jd| ~ 1e-15) along random segments."""
    rng = np.random.default_rng(11)
    out = []
    while len(out) < count:
        a, b = _random_poses(2, int(rng.integers(1 << 30))).tolist()
        da, db = py.indices(*a).det_jd, py.indices(*b).det_jd
        if not (math.isfinite(da) and math.isfinite(db) and da * db < 0):
            continue
        for _ in range(60):
            m = [(u + v) / 2 for u, v in zip(a, b)]
            dm = py.indices(*m).det_jd
            a, da = (m, dm) if dm * da > 0 else (a, da)
            b = b if dm * da > 0 else m
        out.append(tuple(a))
    return out


@pytest.mark.parametrize(('name', 'base', 'plat'), BUILDS[:2] + BUILDS[-1:],
                         ids=[b[0] for b in BUILDS[:2] + BUILDS[-1:]])
def test_edge_cases_equal_reference(name, base, plat):
    py, cc = PythonArithmetic(base, plat, *[Transform.identity()] * 2), \
        CompiledArithmetic(base, plat, *[Transform.identity()] * 2)
    singular = _singular_poses(py)
    assert max(abs(py.indices(*x).det_jd) for x in singular) < 1e-12
    rows_ref, rows_got = [], []
    with np.errstate(all='ignore'):
        for x in EDGE_POSES + singular:
            try:
                a = py.indices(*x)
            except (ValueError, OverflowError, ZeroDivisionError) as err:
                # the reference raises on this input: the compiled core must not say "safe"
                b = cc.indices(*x)
                assert not (abs(b.det_jd) >= 0.015 and b.omega_min_deg >= 1.8), (x, err)
                continue
            b = cc.indices(*x)
            rows_ref.append(_single_tuple(a))
            rows_got.append(_single_tuple(b))
            assert _close(cc.escape_q(x, 0.015, 1.8, b), py.escape_q(x, 0.015, 1.8, a),
                          1e-9, 1e-9), x
    _assert_indices_equal(_stack(rows_ref), _stack(rows_got), name)
    home = py.indices(0.0, 0.7, 0.0, 0.0).q
    for q in [(NAN, *home[1:]), (*home[:3], NAN), (INF, *home[1:]), (1e300, 1e300, *home[2:]),
              (0.0, 0.0, 0.0, 0.0), (-1.0, *home[1:]), (5.0, 5.0, 5.0, 5.0)]:
        for start in [(0.0, 0.7, 0.0, 0.0), singular[0], (NAN, 0.7, 0.0, 0.0)]:
            t_ref, t_got = py.track(start, q, 8), cc.track(start, q, 8)
            assert t_got.iterations == t_ref.iterations, (q, start)
            assert _close(t_got.pose, t_ref.pose, 1e-12, 1e-12), (q, start)
            assert _close([t_got.residual_m], [t_ref.residual_m], 1e-9, 1e-15), (q, start)
            assert (t_got.linear_step is None) == (t_ref.linear_step is None), (q, start)


def test_pose_conversion_equals_reference():
    rng = np.random.default_rng(5)
    for _ in range(300):
        def transform() -> Transform:
            quat = rng.normal(size=4)
            quat = quat / np.linalg.norm(quat)
            return Transform.from_xyz_quat([*rng.uniform(-1, 1, 3), *quat])
        base, body = transform(), transform()
        py = PythonArithmetic(Geometry.default().base_points, Geometry.default().platform_points,
                              base, body)
        cc = CompiledArithmetic(Geometry.default().base_points,
                                Geometry.default().platform_points, base, body)
        quat = rng.normal(size=4)
        quat *= rng.choice([1.0, 1.0 + rng.uniform(-0.02, 0.02)]) / np.linalg.norm(quat)
        values = [*rng.uniform(-2, 2, 3), *quat]
        if rng.random() < 0.1:
            values[int(rng.integers(7))] = rng.choice([NAN, INF, -INF])
        outcomes = []
        for side in (py, cc):
            try:
                outcomes.append(side.convert(*map(float, values)))
            except InputError as err:
                outcomes.append(str(err))
        ref, got = outcomes
        if isinstance(ref, str):
            assert got == ref
            continue
        assert _close(got.pose, ref.pose, 1e-12, 1e-14)
        assert _close([got.y_offset, got.off_model_rad], [ref.y_offset, ref.off_model_rad],
                      1e-12, 1e-14)


def test_approach_equals_reference():
    """
    Compare speed scale and time to limit over a long stream.

    NaN samples, stamps going back, the re-basing of the running sums after 10 s, the leaving
    hysteresis, stops.
    """
    rng = np.random.default_rng(9)
    config = ApproachConfig(leaving_multiplier=1.5, velocity_window_s=0.1)
    base, plat = Geometry.default().base_points, Geometry.default().platform_points
    py = arithmetic('python', base, plat).approach(config, 0.2)
    cc = arithmetic('compiled', base, plat).approach(config, 0.2)
    t = 100.0
    for k in range(30_000):
        t += rng.choice([0.001, 0.002, 0.0]) if rng.random() > 0.001 else -0.5
        r_det = 1.5 + math.sin(k / 300.0) + rng.normal(0, 0.01)
        r_om = 1.3 + math.cos(k / 170.0) + rng.normal(0, 0.01)
        if rng.random() < 0.01:
            r_det = NAN
        stopped = bool(rng.random() < 0.02)
        ref, got = py.update(t, r_det, r_om, stopped), cc.update(t, r_det, r_om, stopped)
        assert _close(got, ref, 1e-9, 1e-12), (k, ref, got)
        assert py.predicted(ref[1]) == cc.predicted(got[1])


@pytest.mark.parametrize('per_pair', [(), (1.8, 1.8, 0.0, 1.8, 2.5, 1.8)],
                         ids=['scalar limit', 'per-pair limits'])
def test_monitor_core_gives_the_same_statuses_with_either_core(per_pair):
    """
    Feed one MonitorCore per core the same input sequence: the same statuses.

    A path through near-singular poses, glitches, NaN, an unsafe pose, pose_source both and
    encoders; the scalar Omega limit and per-pair limits with one pair not judged: the same
    levels, stops, reasons, texts and numbers within the tolerances.
    """
    from pr_singularity_monitor.monitoring.config import CoreConfig
    from pr_singularity_monitor.monitoring.core import MonitorCore
    from pr_singularity_monitor.monitoring.decision import Limits
    from pr_singularity_monitor.kinematics import quaternion_from_angles

    robot = Robot.default()
    rng = np.random.default_rng(13)
    s = np.linspace(0, 1, 600)
    path = np.column_stack([0.09 * np.sin(6 * s), 0.7 + 0.02 * s,
                            np.radians(-4.0) * np.sin(3 * s), np.radians(3.4) * s])
    limits = Limits(omega_limits_deg=per_pair)
    for source in ('both', 'encoders'):
        cores = [MonitorCore(robot, CoreConfig(core=c, pose_source=source, limits=limits))
                 for c in ('python', 'compiled')]
        statuses: list[list] = [[], []]
        t = 1000.0
        for k, x in enumerate(path):
            t += 0.01
            q = [float(v) for v in robot.inverse(x)[0]]
            if k % 97 == 5:
                q[1] += 0.05                        # a glitch
            if k % 131 == 7:
                q[2] = NAN
            quat = [float(v) for v in quaternion_from_angles(x[2], x[3])]
            pos = [float(x[0]), float(rng.normal(0, 1e-4)), float(x[1])]
            for core, out in zip(cores, statuses):
                out.append(core.on_joint_state(['q13', 'q23', 'q33', 'q42'], q, t, t, t))
                out.append(core.on_pose('', t, pos, quat, t, t))
                core.tick(t)
                if k % 150 == 149:
                    out.append(core.reset(t))
        levels = set()
        for a, b in zip(*statuses):
            assert (a is None) == (b is None)
            if a is None:
                continue
            if isinstance(a, tuple) and not hasattr(a, '_fields'):      # reset answers
                assert a == b
                continue
            levels.add(a.level)
            assert (a.level, a.stop, a.reason, a.latched_reason, a.reason_text, a.source,
                    a.dominant_pair) == (b.level, b.stop, b.reason, b.latched_reason,
                                         b.reason_text, b.source, b.dominant_pair)
            for field in ('det_jd', 'det_jd_raw', 'omega_min_deg', 'encoder_det_jd',
                          'encoder_omega_min_deg', 'speed_scale', 'time_to_limit_s'):
                assert _close([getattr(b, field)], [getattr(a, field)], 1e-9, 1e-12), field
            for field in ('pose', 'q', 'omega_deg', 'escape_q', 'encoder_pose'):
                assert _close(getattr(b, field), getattr(a, field), 1e-9, 1e-12), field
        assert len(levels) >= 2, f'{source}: the sequence exercises more than one level'


# --- forward kinematics: the compiled polish against numpy's --------------------------------


def _reachable_q(robot: Robot, rng: np.random.Generator, n: int) -> np.ndarray:
    """Lengths of random poses inside the strokes, with symmetric ones (psi = 0, theta = 0)."""
    g = robot.geometry
    poses = np.column_stack([rng.uniform(-0.15, 0.15, 4 * n), rng.uniform(0.5, 0.9, 4 * n),
                             rng.uniform(-0.6, 0.6, 4 * n), rng.uniform(-0.6, 0.6, 4 * n)])
    poses[: n // 4, 3] = 0.0                    # psi = 0: multiple roots (mirror symmetry)
    poses[n // 4: n // 2, 2] = 0.0              # theta = 0: the degenerate linear system
    q = robot.inverse(poses)
    inside = np.all((q >= np.asarray(g.q_min)) & (q <= np.asarray(g.q_max)), axis=1)
    return q[inside][:n]


@pytest.mark.parametrize('name', [name for name, _ in REPO_GEOMETRIES + IMPORTED])
def test_forward_with_the_compiled_polish_finds_the_same_solutions(name: str) -> None:
    """Same solution set, each pose within 1e-12, same feasibility (the monitor's seeding)."""
    geometry = dict(REPO_GEOMETRIES + IMPORTED)[name]
    robot = Robot(geometry)
    qs = _reachable_q(robot, np.random.default_rng(11), 40)
    assert len(qs) >= 10, 'too few reachable samples to compare'
    solutions = 0
    for q in qs:
        ref, ours = robot.forward(q), robot.forward(q, core='compiled')
        assert len(ours.poses) == len(ref.poses), (name, q, ref.poses, ours.poses)
        np.testing.assert_allclose(ours.poses, ref.poses, rtol=0.0, atol=1e-12)
        np.testing.assert_array_equal(ours.feasible, ref.feasible)
        assert np.all(ours.residual_m <= 1e-9)
        # their indices (C++ batch vs numpy) at poses 1e-12 apart; the dominant pair is not
        # compared: at symmetric poses two pairs tie and the last bit picks one
        np.testing.assert_allclose(ours.det_jd, ref.det_jd, rtol=0.0, atol=1e-10)
        np.testing.assert_allclose(ours.omega_deg, ref.omega_deg, rtol=0.0, atol=1e-7)
        np.testing.assert_allclose(ours.omega_min_deg, ref.omega_min_deg, rtol=0.0, atol=1e-7)
        solutions += len(ref.poses)
    assert solutions >= len(qs)                 # each q is a pose's: at least that one


def test_the_compiled_polish_takes_numpy_steps_on_raw_candidates() -> None:
    """
    The lockstep Newton itself, before the filter, from seeds near the solutions and a NaN.

    Seeds far from any solution are left out on purpose: there Newton is chaotic, and the last
    bit of a sine (numpy's SIMD loops differ by CPU) may decide where it goes.
    """
    from pr_singularity_monitor.kinematics import forward

    robot = Robot.default()
    rng = np.random.default_rng(5)
    core = forward.compiled_core(robot.single.base, robot.single.plat)
    for q in _reachable_q(robot, rng, 20):
        exact = robot.forward(q).poses
        seeds = np.repeat(exact, 6, axis=0) + rng.uniform(-0.02, 0.02, (6 * len(exact), 4))
        seeds[0] = [np.nan, 0.7, 0.0, 0.0]
        x_ref, res_ref = forward._newton(robot.single.base, robot.single.plat, seeds.copy(), q)
        x, res = core.polish(seeds, [float(v) for v in q], forward.NEWTON_ITERATIONS)
        ok = np.isfinite(res_ref) & (res_ref <= forward.ACCEPT_RESIDUAL_M)
        assert np.array_equal(ok, np.isfinite(res) & (res <= forward.ACCEPT_RESIDUAL_M))
        np.testing.assert_allclose(x[ok], x_ref[ok], rtol=0.0, atol=1e-12)
        assert np.isnan(res[0]) and np.isnan(res_ref[0])


def test_forward_rejects_an_unknown_core() -> None:
    with pytest.raises(ValueError, match='core must be one of'):
        Robot.default().forward([0.7] * 4, core='gpu')
