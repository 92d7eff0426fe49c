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

"""The `indices` and `demo` commands: output shape, agreement with the core, clear errors."""

from __future__ import annotations

import json
import math
import os
import pathlib
import subprocess
import sys

from pr_singularity_monitor.cli import main
from pr_singularity_monitor.kinematics import Robot
import pytest

KEYS = {'x', 'z', 'theta_deg', 'psi_deg', 'det_jd', 'det_jd_raw', 'omega_deg', 'dominant_pair',
        'omega_min_deg', 'linear_gap', 'q', 'class'}


def run_cli(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, str, str]:
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_pose_json_matches_core(capsys: pytest.CaptureFixture[str], robot: Robot) -> None:
    code, out, _ = run_cli(capsys, 'indices', '--pose', '0.2174', '0.7052', '27.74', '14',
                           '--json')
    assert code == 0
    (rec,) = json.loads(out)
    assert set(rec) == KEYS
    assert list(rec['omega_deg']) == ['12', '13', '14', '23', '24', '34']
    ind = robot.indices([0.2174, 0.7052, math.radians(27.74), math.radians(14.0)])
    assert rec['det_jd'] == pytest.approx(ind.det_jd[0], rel=1e-12)
    assert rec['omega_deg']['34'] == pytest.approx(ind.omega_deg[0, 5], rel=1e-12)
    assert rec['dominant_pair'] == [3, 4]
    assert rec['q'] == pytest.approx(ind.q[0].tolist())
    assert rec['class'] == 'regular'


def test_csv_input_and_table(tmp_path: pathlib.Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = tmp_path / 'poses.csv'
    path.write_text('x,z,theta_deg,psi_deg\n0.2174,0.7052,27.74,14\n0.087,0.705,-3.93,3.38\n')
    code, out, _ = run_cli(capsys, 'indices', '--csv', str(path), '--json')
    assert code == 0
    recs = json.loads(out)
    assert [r['class'] for r in recs] == ['regular', 'near_type2']
    code, out, _ = run_cli(capsys, 'indices', '--csv', str(path))
    assert code == 0
    lines = out.strip().splitlines()
    assert len(lines) == 4 and 'O34_deg' in lines[0] and 'near_type2' in lines[3]


@pytest.mark.parametrize(('content', 'match'), [
    ('x,z,theta_deg\n0,0.7,0\n', 'missing column'),
    ('x,z,theta_deg,psi_deg\n0,0.7,zero,0\n', ':2: not a number'),
    ('x,z,theta_deg,psi_deg\n', 'no poses'),
    ('x,z,theta_deg,psi_deg\n0,0.7,0,0\n0,0.01,0,0\n', 'pose 1 is unreachable'),
    ('x,z,theta_deg,psi_deg\n0,nan,0,0\n', 'not finite'),
])
def test_bad_csv_is_one_line_error(tmp_path: pathlib.Path, capsys: pytest.CaptureFixture[str],
                                   content: str, match: str) -> None:
    path = tmp_path / 'bad.csv'
    path.write_text(content)
    code, out, err = run_cli(capsys, 'indices', '--csv', str(path))
    assert code == 2 and out == ''
    assert match in err and len(err.strip().splitlines()) == 1


def test_missing_csv_and_bad_geometry(tmp_path: pathlib.Path,
                                      capsys: pytest.CaptureFixture[str]) -> None:
    code, _, err = run_cli(capsys, 'indices', '--csv', str(tmp_path / 'none.csv'))
    assert code == 2 and 'cannot read' in err
    code, _, err = run_cli(capsys, 'indices', '--pose', '0', '0.7', '0', '0',
                           '--geometry', str(tmp_path / 'none.yaml'))
    assert code == 2 and 'geometry' in err


def test_demo_runs_the_main_job(tmp_path: pathlib.Path, capsys: pytest.CaptureFixture[str],
                                monkeypatch: pytest.MonkeyPatch) -> None:
    """
    The demo's three parts, its replay on the fake clock.

    The demo's graph (replay, monitor on the demo's 0.25 s input timeouts, incident recorder)
    runs on rosutil.replay_on_fake_clock instead of the wall-clock pipeline, so that no stall
    of this machine can latch a stale-input stop first: the stop is the trajectory's own, the
    only one. (The wall-clock pipeline has tests of its own, test_nodes_replay.py; `make demo`
    runs it.)
    """
    from pr_singularity_monitor.nodes import pipeline
    from rosutil import replay_on_fake_clock

    monkeypatch.setattr(pipeline, 'replay_through_monitor', replay_on_fake_clock)
    bags = pathlib.Path(__file__).resolve().parent.parent / 'bags'
    code, out, _ = run_cli(capsys, 'demo', '--bags', str(bags), '--out', str(tmp_path))
    assert code == 0
    for name in ('VT1', 'VT2', 'VT3', 'ACT1', 'ACT2', 'ACT3'):
        assert name in out
    assert 'Verification **PASSED**' in out
    assert 'singular stop at pose' in out and 'OMEGA_BELOW_LIMIT' in out
    assert 'not a singular one' not in out, out        # no stale-input stop came first
    assert 'stop still latched at the last pose: True' in out
    incidents = list((tmp_path / 'incidents').glob('incident_*'))     # the stop was kept
    assert len(incidents) == 1 and str(incidents[0]) in out
    report = (tmp_path / 'report.md').read_text()
    assert 'SYNTHETIC DATA' in report and 'Table 5' in report
    code, _, err = run_cli(capsys, 'demo', '--bags', str(tmp_path / 'none'))
    assert code == 2 and 'no bag' in err


def installed_tool(name: str) -> pathlib.Path:
    """Where `ros2 run pr_singularity_monitor <name>` looks: <prefix>/lib/<package>/<name>."""
    for prefix in os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep):
        path = pathlib.Path(prefix) / 'lib' / 'pr_singularity_monitor' / name
        if path.is_file():
            return path
    pytest.fail(f'no {name} under lib/pr_singularity_monitor of AMENT_PREFIX_PATH')


@pytest.mark.parametrize('name', ['indices', 'demo'])
def test_entry_points_run_as_processes(name: str) -> None:
    tool = installed_tool('singularity_tools')
    assert os.access(tool, os.X_OK)
    args = [str(tool), name] + (['--pose', '0.1', '0.7', '0', '0', '--json'] if name == 'indices'
                                else ['--help'])
    done = subprocess.run(args, capture_output=True, text=True, timeout=60, check=False)
    assert done.returncode == 0, done.stderr
    if name == 'indices':
        assert json.loads(done.stdout)[0]['dominant_pair'] == [3, 4]
    else:
        assert 'usage:' in done.stdout


def test_bad_input_gives_no_traceback() -> None:
    done = subprocess.run([sys.executable, '-m', 'pr_singularity_monitor', 'indices', '--pose',
                           '0', '5', '0', '0'], capture_output=True, text=True, timeout=60,
                          check=False)
    assert done.returncode == 2
    assert 'Traceback' not in done.stderr and 'unreachable' in done.stderr
