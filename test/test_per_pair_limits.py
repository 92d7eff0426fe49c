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
Per-pair Omega limits (omega_limits_deg; 0 = pair not judged) in the decision and the node.

And the builders' robot_config_params parameter, on a symmetric five-bar-like build whose pair
14 is aligned at psi = 0 (fixture robot_5p config 1).
"""

from __future__ import annotations

import math
import pathlib

import numpy as np
from pr_singularity_monitor.errors import ConfigError
from pr_singularity_monitor.importers import pr4dof_config
from pr_singularity_monitor.kinematics import Robot
from pr_singularity_monitor.monitoring.decision import (judge, judged_omega, Level, Limits,
                                                        LimitsError, Reason)
import pytest
from rosutil import DrivenMonitor
import test_pr4dof_profile
from test_pr4dof_profile import Pr4dofDriven
import yaml

pr4dof = test_pr4dof_profile.pr4dof  # the fixture, shared with test_pr4dof_profile

FIXTURE = pathlib.Path(__file__).parent / 'data' / 'pr4dof_config_params.yaml'
VECTOR = yaml.safe_load(FIXTURE.read_text())['robot_5p']['geometry'][1]
HOME = np.array([0.0, 0.95, math.radians(5.0), 0.0])      # psi = 0: Omega_14 = 0 by design
PAIR_14_OFF = [1.8, 1.8, 0.0, 1.8, 1.8, 1.8]


def test_judge_skips_an_unjudged_pair_and_keeps_the_others() -> None:
    omega = (75.0, 75.0, 0.0, 29.0, 75.0, 75.0)
    scalar = Limits()
    assert judge(0.05, 0.0, 0, scalar, omega) == (
        Level.STOP, Reason.OMEGA_BELOW_LIMIT | Reason.AC_POINT)
    per_pair = Limits(omega_limits_deg=PAIR_14_OFF)
    assert judge(0.05, 0.0, 0, per_pair, omega) == (Level.OK, Reason.NONE)
    assert judged_omega(omega, per_pair)[:2] == (29.0, (2, 3))
    low = (75.0, 75.0, 0.0, 1.0, 75.0, 75.0)                # pair 23 below its limit: stop
    assert judge(0.05, 0.0, 0, per_pair, low)[1] == Reason.OMEGA_BELOW_LIMIT
    near = (75.0, 75.0, 0.0, 2.0, 75.0, 75.0)               # inside the WARN band of 23
    assert judge(0.05, 0.0, 0, per_pair, near) == (Level.WARN, Reason.NONE)
    assert judge(0.01, 0.0, 0, per_pair, omega)[1] == Reason.DET_BELOW_LIMIT
    nan = (75.0, 75.0, 0.0, math.nan, 75.0, 75.0)
    assert judge(0.05, 0.0, 0, per_pair, nan) == (Level.STOP, Reason.BAD_INPUT)
    # a pair's own limit: pair 34 at 3 deg stops with 5 deg for 34 only
    own = Limits(omega_limits_deg=[1.8, 1.8, 0.0, 1.8, 1.8, 5.0])
    assert judge(0.05, 0.0, 0, own, (75.0, 75.0, 0.0, 29.0, 75.0, 3.0))[0] == Level.STOP
    with pytest.raises(ValueError, match='need the six omega_deg'):
        judge(0.05, 0.0, 0, per_pair)


@pytest.mark.parametrize(('values', 'match'), [
    ([1.8] * 5, 'needs 6 values'),
    ([0.0] * 6, 'judges no pair'),
    ([1.8, 1.8, -1.0, 1.8, 1.8, 1.8], 'pair 14 must be 0 .not judged. or in'),
    ([1.8, 1.8, math.nan, 1.8, 1.8, 1.8], 'pair 14 must be 0 .not judged. or in'),
])
def test_bad_per_pair_limits_are_refused(values, match: str) -> None:
    with pytest.raises(LimitsError, match=match):
        Limits(omega_limits_deg=values)


def test_unjudged_pairs_are_named() -> None:
    assert Limits(omega_limits_deg=PAIR_14_OFF).unjudged_pairs == ('14',)
    assert Limits().unjudged_pairs == ()
    assert Limits(omega_limit_deg=2.0).pair_limits == (2.0,) * 6


@pytest.fixture()
def five_bar(tmp_path: pathlib.Path) -> tuple[Robot, str]:
    """Return the fixture's robot_5p config 1 and a geometry file with its strokes."""
    g = pr4dof_config.import_geometry(FIXTURE, 'robot_5p', 1)
    path = tmp_path / 'five_bar.yaml'
    path.write_text(pr4dof_config.geometry_yaml(g, 'fixture'))
    robot = Robot(g)
    assert not robot.pose_violations(HOME, robot.inverse(HOME)[0])
    return robot, str(path)


def _run(m: Pr4dofDriven, robot: Robot, seconds: float = 0.5) -> None:
    for _ in range(int(seconds / 0.01)):
        m.pr_pair(robot, HOME)


def test_node_pair_14_off_does_not_stop_the_home_pose(pr4dof, five_bar) -> None:
    robot, geometry_file = five_bar
    m = pr4dof(geometry_file=geometry_file, omega_limits_deg=PAIR_14_OFF)
    _run(m, robot)
    last = m.status[-1]
    assert not m.stop and not last.stop, last.reason_text
    assert last.omega_deg[2] < 1e-6                        # all six are still published
    assert tuple(last.dominant_pair) != (1, 4)              # over the judged pairs only
    judged = [v for k, v in enumerate(last.omega_deg) if k != 2]
    assert last.omega_min_deg == pytest.approx(min(judged))
    assert list(last.limits.omega_limits_deg) == PAIR_14_OFF     # for the dashboard
    diags = []
    m.node.diag_pub.publish = diags.append
    m.node.publish_diagnostics()
    status = diags[-1].status[0]
    values = {kv.key: kv.value for kv in status.values}
    assert status.level == status.WARN and '14' in status.message
    assert values['unjudged_pairs'] == '14'


def test_node_scalar_limit_stops_the_same_pose(pr4dof, five_bar) -> None:
    robot, geometry_file = five_bar
    m = pr4dof(geometry_file=geometry_file, omega_limit_deg=1.8)
    _run(m, robot)
    assert m.stop
    assert m.status[-1].latched_reason & int(Reason.AC_POINT)
    assert tuple(m.status[-1].dominant_pair) == (1, 4)


def test_robot_config_params_wins_over_geometry_file(pr4dof, five_bar) -> None:
    """
    Let robot_config_params win over geometry_file.

    Their 11-vector on the Table 1 file: the 5P build is monitored (no IK mismatch), with
    geometry_file's strokes kept.
    """
    robot, _ = five_bar
    m = pr4dof(robot_config_params=[float(v) for v in VECTOR], omega_limits_deg=PAIR_14_OFF)
    g = m.node.core.robot.geometry
    assert (g.R1, g.ds, g.beta_MB) == (VECTOR[0], VECTOR[3], VECTOR[9])
    assert g.q_max == Robot.default().geometry.q_max
    _run(m, robot)
    assert not m.stop, m.status[-1].reason_text


def test_robot_config_params_is_pr4dof_only(ros_context, tmp_path: pathlib.Path) -> None:
    with pytest.raises(ConfigError, match='pr4dof only'):
        DrivenMonitor(ros_context, {'robot_config_params': [float(v) for v in VECTOR],
                                    'state_file': str(tmp_path / 's')})
    with pytest.raises(ConfigError, match='needs 11 values'):
        DrivenMonitor(ros_context, {'input_profile': 'pr4dof', 'robot_config_params': [0.5] * 10,
                                    'state_file': str(tmp_path / 's')})


def test_dashboard_fields_carry_the_per_pair_limits(pr4dof, five_bar) -> None:
    from pr_singularity_monitor.dashboard.state import status_fields
    robot, geometry_file = five_bar
    m = pr4dof(geometry_file=geometry_file, omega_limits_deg=PAIR_14_OFF)
    _run(m, robot, 0.1)
    fields = status_fields(m.status[-1])
    assert fields['omega_limits_deg'] == PAIR_14_OFF
    scalar = pr4dof(geometry_file=geometry_file)
    _run(scalar, robot, 0.1)
    assert status_fields(scalar.status[-1])['omega_limits_deg'] == [1.8] * 6
