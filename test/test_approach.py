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
Approaching a singularity: speed_scale, time_to_limit_s and escape_q.

speed_scale at and between the thresholds (and its hysteresis), time_to_limit_s on
constant-velocity ramps and on the simulator's noisy trajectories, escape_q against central
finite differences and a small actuator step along it raising r.
"""

from __future__ import annotations

import math

import numpy as np
from pr_singularity_monitor.kinematics import Robot
from pr_singularity_monitor.kinematics.gradients import escape
from pr_singularity_monitor.monitoring.approach import Approach, ApproachConfig, band_scale
from pr_singularity_monitor.monitoring.decision import Level, Reason
from pr_singularity_monitor.monitoring.floats import track
import pytest
from rosutil import DrivenMonitor

DET_LIMIT, OMEGA_LIMIT, MARGIN = 0.015, 1.80, 0.2
SAFE = np.array([0.1, 0.7, 0.0, 0.0])
UNSAFE = np.array([0.087, 0.705, math.radians(-3.93), math.radians(3.38)])
POSES = [SAFE, UNSAFE, np.array([0.05, 0.66, 0.2, -0.3]),
         np.array([0.2174, 0.7052, math.radians(27.74), math.radians(14.0)]),
         np.array([0.0, 0.72, math.radians(-10.0), math.radians(20.0)])]


def relative(robot: Robot, x: np.ndarray) -> tuple[float, float]:
    """(r_det, r_omega) from the numpy indices (not the float path under test)."""
    ind = robot.indices(np.asarray(x)[None])
    return abs(float(ind.det_jd[0])) / DET_LIMIT, float(ind.omega_min_deg[0]) / OMEGA_LIMIT


def ratio(robot: Robot, x: np.ndarray) -> float:
    return min(relative(robot, x))


# --- speed_scale ------------------------------------------------------------------------------

@pytest.mark.parametrize('r, expected', [(0.5, 0.0), (1.0, 0.0), (1.05, 0.25), (1.1, 0.5),
                                         (1.2, 1.0), (1.5, 1.0)])
def test_speed_scale_at_and_between_the_thresholds(r: float, expected: float) -> None:
    a = Approach(ApproachConfig(), MARGIN)
    scale, _ = a.update(1.0, r, r, stopped=False)
    assert scale == pytest.approx(expected, abs=1e-12)


def test_speed_scale_is_zero_while_stopped_and_with_a_zero_band() -> None:
    a = Approach(ApproachConfig(), MARGIN)
    assert a.update(1.0, 1.5, 1.5, stopped=True)[0] == 0.0
    assert band_scale(1.01, 0.0) == 1.0 and band_scale(1.0, 0.0) == 0.0


def test_hysteresis_off_follows_the_formula_on_an_oscillation() -> None:
    a = Approach(ApproachConfig(), MARGIN)
    for k in range(200):
        r = 1.2 + 0.05 * math.sin(k / 5.0)            # around the WARN boundary
        scale, _ = a.update(k * 0.01, r, 2.0, stopped=False)
        assert scale == pytest.approx(min(max((r - 1.0) / MARGIN, 0.0), 1.0))


def test_hysteresis_on_never_speeds_up_on_a_turn() -> None:
    """
    Leaving multiplier 2: while r oscillates around the WARN boundary, the scale never rises.

    The controller sees the scale fall with r and then hold; it rises only along the leaving band
    (r - 1) / 0.4.
    """
    a = Approach(ApproachConfig(leaving_multiplier=2.0), MARGIN)
    previous = None
    for k in range(400):
        r = 1.2 + 0.05 * math.sin(k / 5.0)
        scale, _ = a.update(k * 0.01, r, 2.0, stopped=False)
        assert scale <= min(max((r - 1.0) / MARGIN, 0.0), 1.0) + 1e-12   # never above formula
        if previous is not None and scale > previous + 1e-12:
            assert scale == pytest.approx((r - 1.0) / (2 * MARGIN))      # rising: leaving band
        previous = scale
    assert 0.3 < previous < 0.8                  # neither stuck at 0 nor back at full speed
    for k in range(400, 800):                    # r leaves for good
        scale, _ = a.update(k * 0.01, 1.2 + (k - 400) * 0.01, 9.0, stopped=False)
    assert scale == 1.0


# --- time_to_limit_s --------------------------------------------------------------------------

@pytest.mark.parametrize('remaining_s', [0.3, 0.6, 1.0, 1.5])
def test_time_to_limit_on_a_constant_velocity_ramp(robot: Robot, remaining_s: float) -> None:
    """
    The platform moves at constant velocity from SAFE towards UNSAFE's side.

    r(X(t)) is found where it crosses 1 (bisection on the numpy indices), and the estimate at
    remaining_s before that is within 20 %.
    """
    direction = UNSAFE - SAFE
    speed = 0.25                                    # of the SAFE->UNSAFE span per second

    def x_at(t: float) -> np.ndarray:
        return SAFE + direction * speed * t

    lo, hi = 0.0, 1.0 / speed * 1.5
    assert ratio(robot, x_at(lo)) > 1 > ratio(robot, x_at(hi))
    for _ in range(60):
        mid = (lo + hi) / 2
        lo, hi = (mid, hi) if ratio(robot, x_at(mid)) > 1 else (lo, mid)
    t_cross = lo
    t_now = t_cross - remaining_s
    assert t_now > 0.1
    a = Approach(ApproachConfig(), MARGIN)
    ttl = math.nan
    for t in np.arange(t_now - 0.2, t_now + 1e-9, 1 / 120):
        _, ttl = a.update(float(t), *relative(robot, x_at(float(t))), stopped=False)
    assert ttl == pytest.approx(remaining_s, rel=0.2)


def test_time_to_limit_edges() -> None:
    a = Approach(ApproachConfig(), MARGIN)
    assert math.isnan(a.update(0.0, 1.5, 2.0, False)[1])      # too few samples
    a.update(0.01, 1.5, 2.0, False)
    assert a.update(0.02, 1.6, 2.1, False)[1] == math.inf      # rising
    assert a.update(0.03, 0.9, 2.1, False)[1] == 0.0            # at / past the limit
    b = Approach(ApproachConfig(), MARGIN)
    for k in range(5):
        b.update(k * 0.01, 1.5, 2.0, False)
    assert b.update(0.05, 1.5, 2.0, False)[1] == math.inf      # not falling
    c = Approach(ApproachConfig(), MARGIN)                      # the non-binding index falls
    for k in range(6):
        _, ttl = c.update(k * 0.01, 1.3, 1.5 - 0.1 * k * 0.01, False)
    assert ttl == pytest.approx((1.5 - 0.1 * 0.05 - 1.0) / 0.1)


@pytest.mark.parametrize('name', ['TT1', 'TT2', 'ACT1', 'VT3'])
def test_time_to_limit_on_the_simulators_noisy_trajectories(robot: Robot, name: str) -> None:
    """
    Shipped SYNTHETIC bags (simulated mocap noise, 120 Hz) that cross r = 1 at a steady pace.

    Over 0.3-1.5 s before the recorded poses first reach r <= 1 (at a roughly steady pace), the
    median of estimate / truth is within 0.8-1.3 and no estimate says +inf (the index is falling).
    Bags whose platform decelerates into the limit (TT4, VT2) are first order's known blind spot:
    docs/approach.md shows them.
    """
    import pathlib

    from pr_singularity_monitor.analysis.recording import load_recording
    rec = load_recording(pathlib.Path(__file__).resolve().parents[1] / 'bags' / name)
    ind = robot.indices(rec.x_pose)
    r_det, r_om = np.abs(ind.det_jd) / DET_LIMIT, ind.omega_min_deg / OMEGA_LIMIT
    below = np.nonzero(np.minimum(r_det, r_om) <= 1.0)[0]
    assert len(below)
    t_cross = rec.t_pose[below[0]]
    a = Approach(ApproachConfig(), MARGIN)
    ratios = []
    for t, rd, ro in zip(rec.t_pose[:below[0]], r_det[:below[0]], r_om[:below[0]]):
        _, ttl = a.update(float(t), float(rd), float(ro), stopped=False)
        remaining = t_cross - t
        if 0.3 <= remaining <= 1.5:
            ratios.append(ttl / remaining)
    assert len(ratios) > 100 and all(math.isfinite(v) for v in ratios)
    assert 0.8 <= float(np.median(ratios)) <= 1.3


# --- escape_q ---------------------------------------------------------------------------------

def numeric_escape(robot: Robot, x: np.ndarray, h: float = 1e-6) -> np.ndarray:
    """
    Compute central differences of r(X) (numpy indices) through dX/dq = (dq/dX)^-1.

    dq/dX comes from central differences of the inverse kinematics: no closed form reused.
    """
    grad_x = np.array([(ratio(robot, x + h * e) - ratio(robot, x - h * e)) / (2 * h)
                       for e in np.eye(4)])
    jac = np.column_stack([(robot.inverse(x + h * e)[0] - robot.inverse(x - h * e)[0]) / (2 * h)
                           for e in np.eye(4)])
    g = grad_x @ np.linalg.inv(jac)
    return g / np.linalg.norm(g)


@pytest.mark.parametrize('k', range(len(POSES)))
def test_escape_q_matches_finite_differences(robot: Robot, k: int) -> None:
    x = POSES[k]
    e = escape(robot.single.base, robot.single.plat, tuple(float(v) for v in x), DET_LIMIT,
               OMEGA_LIMIT)
    np.testing.assert_allclose(e.escape_q, numeric_escape(robot, x), atol=1e-6)
    assert e.ratio == pytest.approx(ratio(robot, x), rel=1e-12)


@pytest.mark.parametrize('k', range(len(POSES)))
def test_a_small_actuator_step_along_escape_q_raises_r(robot: Robot, k: int) -> None:
    x = POSES[k]
    e = escape(robot.single.base, robot.single.plat, tuple(float(v) for v in x), DET_LIMIT,
               OMEGA_LIMIT)
    q = robot.inverse(x)[0]
    r0 = ratio(robot, x)
    for sign, rises in ((1.0, True), (-1.0, False)):
        q_step = q + sign * 1e-4 * np.asarray(e.escape_q)           # 0.1 mm
        moved = track(robot.single.base, robot.single.plat, tuple(x), q_step, 20)
        assert moved.residual_m < 1e-9
        assert (ratio(robot, np.array(moved.pose)) > r0) is rises


def test_escape_q_is_nan_at_a_singular_jacobian(robot: Robot) -> None:
    """Bisection along SAFE -> UNSAFE -> beyond to det_jd = 0 (a Type II singularity)."""
    def det(s: float) -> float:
        return float(robot.indices((SAFE + (UNSAFE - SAFE) * s)[None]).det_jd[0])
    lo, hi = 0.0, 5.0
    assert det(lo) * det(hi) < 0
    for _ in range(80):
        mid = (lo + hi) / 2
        lo, hi = (mid, hi) if det(mid) * det(lo) > 0 else (lo, mid)
    x = SAFE + (UNSAFE - SAFE) * lo
    e = escape(robot.single.base, robot.single.plat, tuple(float(v) for v in x), DET_LIMIT,
               OMEGA_LIMIT)
    assert all(math.isnan(v) for v in e.escape_q)


# --- through the node ---------------------------------------------------------------------

def test_the_node_publishes_the_three_fields_and_the_topic(ros_context, robot: Robot,
                                                           tmp_path) -> None:
    m = DrivenMonitor(ros_context, {'state_file': str(tmp_path / 's.json')})
    speeds: list[float] = []
    m.node.speed_pub.publish = lambda msg: speeds.append(msg.data)
    try:
        dt = 1 / 120
        path = [SAFE + (UNSAFE - SAFE) * s for s in np.linspace(0.0, 1.0, 240)]
        for x in path:
            m.joints(robot.inverse(x)[0])
            m.pose(x)
            m.advance(dt)
        assert len(speeds) == len(m.status)
        assert [s.speed_scale for s in m.status] == speeds
        stop_at = next(k for k, s in enumerate(m.status) if s.stop and k > 5)
        early = m.status[5:stop_at]
        assert early and early[0].speed_scale > 0.0
        assert all(s.speed_scale == 0.0 for s in m.status[stop_at:])
        predicted = [k for k, s in enumerate(m.status) if s.reason & Reason.PREDICTED]
        assert predicted and predicted[0] < stop_at        # a warning before the stop
        first = m.status[predicted[0]]
        assert first.level >= Level.WARN and 0 < first.time_to_limit_s < 0.5
        assert not (first.stop and first.reason & ~(Reason.PREDICTED | Reason.LATCHED)) or \
            predicted[0] >= stop_at
        k = stop_at - 1
        np.testing.assert_allclose(m.status[k].escape_q,
                                   numeric_escape(robot, np.array(m.status[k].pose)), atol=1e-6)
    finally:
        m.destroy()


# --- offline reporting ----------------------------------------------------------------------

def test_check_trajectory_reports_speed_and_the_first_warning(tmp_path, capsys,
                                                              robot: Robot) -> None:
    """
    A plan at constant velocity from SAFE past VT2's end (120 Hz) reports speed and warning.

    The lowest speed_scale is 0 and the first PREDICTED warning comes 0.4-0.6 s before the first
    sample below the limits (horizon 0.5 s, first order on a nearly straight r).
    """
    import json

    from pr_singularity_monitor.cli import main
    t = np.arange(0.0, 5.0, 1 / 120)
    poses = SAFE + np.outer(t * 0.25, UNSAFE - SAFE)
    plan = tmp_path / 'plan.csv'
    plan.write_text('t,x,z,theta_deg,psi_deg\n' + ''.join(
        f'{tk:.6f},{x:.8f},{z:.8f},{math.degrees(th):.8f},{math.degrees(ps):.8f}\n'
        for tk, (x, z, th, ps) in zip(t, poses)))
    assert main(['check-trajectory', str(plan), '--json']) == 0
    result = json.loads(capsys.readouterr().out)
    assert result['speed_scale_min'] == 0.0
    lead = result['first_time_s'] - result['first_predicted_time_s']
    assert 0.4 <= lead <= 0.6


def test_lead_time_and_false_warnings_on_constructed_sequences() -> None:
    from pr_singularity_monitor.analysis.warnings import Along, false_warnings, lead_time
    t = np.arange(20) * 0.05
    predicted = np.zeros(20, dtype=bool)
    predicted[[2, 3]] = True                      # a warning 0.7 s before the stop: false
    predicted[[10, 12, 13, 14, 15]] = True        # in force from sample 10 (gap 0.05 bridged)
    along = Along(np.zeros(20), np.zeros(20), predicted, 15)
    assert lead_time(t, along, bridge_s=0.1) == pytest.approx(0.25)
    assert false_warnings(t, along, horizon_s=0.5) == 1
    assert lead_time(t, along._replace(stop_sample=None), 0.1) is None
    assert false_warnings(t, along._replace(stop_sample=None), 0.5) == 3


def test_analyze_reports_the_lead_time_on_a_stopping_bag(robot: Robot) -> None:
    """
    TT2 (SYNTHETIC) approaches steadily: the warning is in force about the horizon before the stop.

    A bag that never stops has no lead time.
    """
    import pathlib

    from pr_singularity_monitor.analysis.analyze import analyze
    from pr_singularity_monitor.analysis.recording import load_recording
    from pr_singularity_monitor.monitoring.decision import Limits
    bags = pathlib.Path(__file__).resolve().parents[1] / 'bags'
    stopping = analyze(load_recording(bags / 'TT2'), robot, Limits()).summary['approach']
    assert 0.3 <= stopping['lead_time_s'] <= 0.8
    assert stopping['stop_s'] - stopping['first_predicted_s'] >= stopping['lead_time_s'] - 1e-9
    assert stopping['speed_scale_min'] == 0.0
    safe = analyze(load_recording(bags / 'TT7'), robot, Limits()).summary['approach']
    assert safe['lead_time_s'] is None and safe['stop_s'] is None
    assert safe['speed_scale_min'] > 0.5


def test_a_warning_that_turns_back_never_stops(ros_context, robot: Robot, tmp_path) -> None:
    """
    A fast approach that turns back before the limit never stops.

    PREDICTED (WARN) while the limit is near at that pace, never a stop, nothing latched, and
    speed_scale back to 1 afterwards.
    """
    m = DrivenMonitor(ros_context, {'state_file': str(tmp_path / 's.json')})
    try:
        dt = 1 / 120
        near = SAFE + 0.72 * (UNSAFE - SAFE)            # r ~ 1.01, just above the limit
        path = [SAFE] * 30 + [SAFE + (near - SAFE) * s for s in np.linspace(0, 1, 60)] + \
            [near + (SAFE - near) * s for s in np.linspace(0, 1, 60)] + [SAFE] * 30
        for x in path:
            m.joints(robot.inverse(x)[0])
            m.pose(x)
            m.advance(dt)
        judged = m.status[5:]
        assert any(s.reason & Reason.PREDICTED for s in judged)
        assert not any(s.stop for s in judged)
        assert m.status[-1].latched_reason == 0 and m.status[-1].level == Level.OK
        assert m.status[-1].speed_scale == 1.0
        assert min(s.speed_scale for s in judged) < 0.2
    finally:
        m.destroy()
