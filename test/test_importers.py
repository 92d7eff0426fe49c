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
import-motive and import-pr4dof on fixtures these tests write (no lab data in the repository).

CRLF, a truncated last line, empty Motive cells, a decoy rigid body, millimetres, an Euler
export refused; the bags read by rosbags, by Foxglove's mcap reader, by `analyze`, and
replayed through the monitor.
"""

from __future__ import annotations

import datetime
import json
import math
import pathlib
import subprocess
import sys

from mcap.reader import make_reader
import numpy as np
from pr_singularity_monitor.analysis.recording import load_recording
from pr_singularity_monitor.bagio import deserialize, read_bag
from pr_singularity_monitor.kinematics import quaternion_from_angles, Robot
from pr_singularity_monitor.nodes.pipeline import replay_through_monitor
import pytest
from rosutil import STALL_PROOF

START = '2016-01-05 03.49.50.755 PM'
START_NS = int(datetime.datetime(2016, 1, 5, 15, 49, 50,
                                 tzinfo=datetime.timezone.utc).timestamp()) * 10**9 + 755_000_000
RATE = 120.0
REPLAY_PARAMS = {**STALL_PROOF, 'max_stamp_skew_s': 0.3}
"""Replays here test the imported bags, not this shared machine's stalls."""


def cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, '-m', 'pr_singularity_monitor', *args],
                          capture_output=True, text=True, timeout=120)


def path_poses(n: int) -> np.ndarray:
    """Return a gentle safe trajectory (x, z, theta, psi)."""
    s = np.linspace(0.0, 1.0, n)
    return np.column_stack([0.05 + 0.04 * s, 0.68 + 0.02 * s, np.radians(5 * s),
                            np.radians(-8 * s)])


# --- Motive ---------------------------------------------------------------------------------

def to_motive(x: np.ndarray) -> tuple[list[float], list[float]]:
    """
    Convert a robot pose to Motive Y-up cells, by hand.

    X = x, Y = z, Z = -y (y = 0 here), and the quaternion's axis the same way.
    """
    qx, qy, qz, qw = quaternion_from_angles(x[2], x[3])
    return [float(qx), float(qz), float(-qy), float(qw)], [float(x[0]), float(x[1]), 0.0]


def write_take(path: pathlib.Path, poses: np.ndarray, *, units: str = 'Meters',
               rotation: str = 'Quaternion', gaps: tuple[int, ...] = (),
               newline: str = '\r\n', bad_row: int | None = None, start: str = START,
               parent_row: bool = False) -> None:
    scale = {'Meters': 1.0, 'Millimeters': 1000.0, 'Centimeters': 100.0}.get(units, 1.0)
    meta = ['Format Version', '1.23', 'Take Name', 'knee_session', 'Take Notes', '',
            'Capture Frame Rate', '120.000000', 'Export Frame Rate', '120.000000',
            'Capture Start Time', start, 'Capture Start Frame', '0',
            'Total Frames in Take', str(len(poses)), 'Total Exported Frames', str(len(poses)),
            'Rotation Type', rotation, 'Length Units', units, 'Coordinate Space', 'Global']
    # columns: decoy rigid body (8), platform (8), one platform marker (4), one loose marker (3)
    kinds = ['Rotation'] * 4 + ['Position'] * 3 + ['Mean Marker Error']
    types = ['', 'Type'] + ['Rigid Body'] * 8 + ['Rigid Body'] * 8 + \
        ['Rigid Body Marker'] * 4 + ['Marker'] * 3
    names = ['', 'Name'] + ['Decoy'] * 8 + ['Platform'] * 8 + ['Platform:Marker1'] * 4 + \
        ['Unlabeled 1000'] * 3
    ids = ['', 'ID'] + ['1'] * 8 + ['2'] * 8 + ['2:1'] * 4 + ['1000'] * 3
    kind_row = ['', ''] + kinds + kinds + ['Position'] * 3 + ['Marker Quality'] + ['Position'] * 3
    axes = ['Frame', 'Time (Seconds)'] + ['X', 'Y', 'Z', 'W', 'X', 'Y', 'Z', ''] * 2 + \
        ['X', 'Y', 'Z', ''] + ['X', 'Y', 'Z']
    parent = [','.join(['', 'Parent'] + [''] * (len(types) - 2))] if parent_row else []
    lines = [','.join(meta), '', ','.join(types), ','.join(names), ','.join(ids), *parent,
             ','.join(kind_row), ','.join(axes)]
    for k, x in enumerate(poses):
        quat, pos = to_motive(x)
        decoy = [0.0, 0.0, 0.0, 1.0, 1.0 * scale, 2.0 * scale, 3.0 * scale, 0.0001]
        if k in gaps:
            body = [''] * 8
        else:
            body = quat + [p * scale for p in pos] + [0.0002]
        cells = [str(k), f'{k / RATE:.6f}'] + [repr(v) if v != '' else '' for v in decoy] + \
            [repr(v) if v != '' else '' for v in body] + ['1', '2', '3', '0.5', '4', '5', '6']
        if k == bad_row:
            cells = cells[:-1]
        lines.append(','.join(cells))
    path.write_text(newline.join(lines) + newline, newline='')


def poses_in_bag(bag: pathlib.Path) -> tuple[np.ndarray, np.ndarray]:
    rec = load_recording(bag)
    stamps = [deserialize(m).header.stamp for m in read_bag(bag).messages
              if m.topic == '/mocap/platform/pose']
    return rec.x_pose, np.array([s.sec * 10**9 + s.nanosec for s in stamps])


@pytest.mark.parametrize('units', ['Meters', 'Millimeters', 'Centimeters'])
def test_motive_take_becomes_a_bag(tmp_path, units: str) -> None:
    poses = path_poses(240)
    take = tmp_path / 'take.csv'
    gaps = (10, 11, 12, 100)
    write_take(take, poses, units=units, gaps=gaps)
    out = tmp_path / 'bag'
    r = cli('import-motive', str(take), '--rigid-body', 'Platform', '--out', str(out))
    assert r.returncode == 0, r.stderr
    assert '/mocap/platform/pose: 236 messages' in r.stdout
    assert 'gaps (untracked frames, no message): 4' in r.stdout
    x, stamps = poses_in_bag(out)
    kept = [k for k in range(len(poses)) if k not in gaps]
    np.testing.assert_allclose(x, poses[kept], atol=1e-9)
    expected = START_NS + np.round(np.array(kept) / RATE * 1e9).astype(np.int64)
    assert np.all(np.abs(stamps - expected) <= 1000)       # 1 us: the take's 6 decimals
    # Foxglove's mcap reader reads it too
    mcap_file = next(out.glob('*.mcap'))
    with open(mcap_file, 'rb') as fh:
        count = sum(1 for _ in make_reader(fh).iter_messages())
    assert count == len(kept)


def test_motive_custom_transform_replaces_the_default(tmp_path) -> None:
    poses = path_poses(50)
    take = tmp_path / 'take.csv'
    write_take(take, poses)
    out = tmp_path / 'bag'
    # identity + 1 m shift along x: the Y-up numbers pass through, shifted
    r = cli('import-motive', str(take), '--rigid-body', 'Platform', '--out', str(out),
            '--mocap-to-base', '1', '0', '0', '0', '0', '0', '1')
    assert r.returncode == 0, r.stderr
    msgs = [deserialize(m) for m in read_bag(out).messages]
    quat, pos = to_motive(poses[7])
    p = msgs[7].pose.position
    assert (p.x, p.y, p.z) == pytest.approx((pos[0] + 1.0, pos[1], pos[2]), abs=1e-12)


def _refused(tmp_path, r: subprocess.CompletedProcess, out: pathlib.Path, text: str) -> None:
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and text in lines[0], r.stderr
    assert not out.exists()
    assert not list(tmp_path.glob('.bag.*'))            # no scratch folder left either


@pytest.mark.parametrize(('start', 'parent_row'), [
    ('2016-01-05 03.49.50.755 P.M.', False), ('2016-01-05 03.49.50.755 p. m.', True),
    ('2016-01-05 15.49.50.755', True)])
def test_motive_header_variants(tmp_path, start: str, parent_row: bool) -> None:
    """Motive 3's Parent row below ID; the 12 h suffix as other Windows locales write it."""
    poses = path_poses(24)
    take, out = tmp_path / 'take.csv', tmp_path / 'bag'
    write_take(take, poses, start=start, parent_row=parent_row)
    r = cli('import-motive', str(take), '--rigid-body', 'Platform', '--out', str(out))
    assert r.returncode == 0, r.stderr
    got, stamps = poses_in_bag(out)
    np.testing.assert_allclose(got, poses, atol=1e-9)
    assert stamps[0] == START_NS                            # frame 0 at Time 0.000000
    assert abs(stamps[-1] - (START_NS + round(23 / RATE * 1e9))) <= 1000   # 6 decimals


def test_motive_refusals(tmp_path) -> None:
    poses = path_poses(30)
    out = tmp_path / 'bag'
    euler = tmp_path / 'euler.csv'
    write_take(euler, poses, rotation='XYZ')
    _refused(tmp_path, cli('import-motive', str(euler), '--rigid-body', 'Platform', '--out',
                           str(out)), out, 'Rotation Type')
    take = tmp_path / 'take.csv'
    write_take(take, poses)
    r = cli('import-motive', str(take), '--rigid-body', 'Knee', '--out', str(out))
    _refused(tmp_path, r, out, "no rigid body 'Knee'")
    assert 'Decoy' in r.stderr and 'Platform' in r.stderr
    inches = tmp_path / 'inches.csv'
    write_take(inches, poses, units='Inches')
    _refused(tmp_path, cli('import-motive', str(inches), '--rigid-body', 'Platform', '--out',
                           str(out)), out, 'Length Units')
    short = tmp_path / 'short.csv'
    write_take(short, poses, bad_row=20)
    _refused(tmp_path, cli('import-motive', str(short), '--rigid-body', 'Platform', '--out',
                           str(out)), out, 'short.csv:28')     # frame 20 = line 8 + 20


# --- controller logs --------------------------------------------------------------------------

def write_log(path: pathlib.Path, rows: np.ndarray, *, truncate: bool = False) -> None:
    text = ''.join(' '.join(f'{v:.8f}' for v in row) + '\r\n' for row in rows)
    if truncate:
        text += ' '.join(f'{v:.8f}' for v in rows[-1])[:13]      # a file cut mid-line
    path.write_bytes(text.encode())


@pytest.fixture()
def logs(tmp_path, robot: Robot):
    poses = path_poses(150)
    q = robot.inverse(poses)
    omega = robot.indices(poses).omega_deg + 0.01        # the controller's own numbers
    write_log(tmp_path / 'med_cart.txt', poses, truncate=True)
    write_log(tmp_path / 'med_qind.txt', q)
    write_log(tmp_path / 'ref_cart.txt', poses[:120])       # shorter: keeps its own rows
    write_log(tmp_path / 'med_angOTS.txt', omega)
    return tmp_path, poses, q, omega


def test_controller_logs_become_a_bag(logs) -> None:
    folder, poses, q, omega = logs
    out = folder / 'bag'
    r = cli('import-pr4dof', '--pose', str(folder / 'med_cart.txt'), '--joints',
            str(folder / 'med_qind.txt'), '--reference', str(folder / 'ref_cart.txt'), '--ots',
            str(folder / 'med_angOTS.txt'), '--start-time', '2024-03-01T10:15:00+01:00',
            '--out', str(out))
    assert r.returncode == 0, r.stderr
    assert 'med_cart.txt:151: last line has no line ending' in r.stderr
    assert 'different lengths' in r.stderr
    for topic, n in (('/mocap/platform/pose', 150), ('/joint_states', 150),
                     ('/reference/pose', 120), ('/controller/ang_ots', 150)):
        assert f'{topic}: {n} messages' in r.stdout
    assert 'dropped lines: 1' in r.stdout
    bag = read_bag(out)
    start = int(datetime.datetime(2024, 3, 1, 9, 15, tzinfo=datetime.timezone.utc)
                .timestamp()) * 10**9
    joints = [m for m in bag.messages if m.topic == '/joint_states']
    assert [m.timestamp_ns for m in joints[:3]] == [start, start + 10**7, start + 2 * 10**7]
    np.testing.assert_allclose(deserialize(joints[42]).position, q[42], atol=1e-8)
    ots = [deserialize(m) for m in bag.messages if m.topic == '/controller/ang_ots']
    np.testing.assert_allclose(ots[5].ots_ang, omega[5], atol=1e-8)
    rec = load_recording(out)
    np.testing.assert_allclose(rec.x_pose, poses, atol=1e-8)
    metadata = (out / 'metadata.yaml').read_text()
    assert 'forward kinematics of its encoders' in metadata


def test_analyze_compares_with_the_controllers_omega(logs) -> None:
    folder, poses, q, omega = logs
    out = folder / 'bag'
    assert cli('import-pr4dof', '--pose', str(folder / 'med_cart.txt'), '--joints',
               str(folder / 'med_qind.txt'), '--ots', str(folder / 'med_angOTS.txt'),
               '--out', str(out)).returncode == 0
    r = cli('analyze', str(out), '--json')
    assert r.returncode == 0, r.stderr
    summary = json.loads(r.stdout)
    assert summary['controller_omega_max_diff_deg'] == pytest.approx(0.01, abs=1e-6)


@pytest.mark.parametrize('bad, where', [('letters', 'med_qind.txt:7: a non-numeric'),
                                        ('columns', 'med_qind.txt:7: 3 columns')])
def test_controller_log_refusals(logs, bad: str, where: str) -> None:
    folder, poses, q, omega = logs
    lines = (folder / 'med_qind.txt').read_bytes().split(b'\r\n')
    lines[6] = b'0.5 abc 0.5 0.5' if bad == 'letters' else b'0.5 0.5 0.5'
    (folder / 'med_qind.txt').write_bytes(b'\r\n'.join(lines))
    out = folder / 'bag'
    r = cli('import-pr4dof', '--pose', str(folder / 'med_cart.txt'), '--joints',
            str(folder / 'med_qind.txt'), '--out', str(out))
    assert r.returncode == 2
    assert where in r.stderr.strip().splitlines()[-1]
    assert not out.exists() and not list(folder.glob('.bag.*'))


def test_imported_logs_replay_through_the_monitor(logs) -> None:
    """
    The controller logs' bag replays through the monitor.

    The monitor judges every pair safe after the start-up stop (the path is safe).
    """
    folder, poses, q, omega = logs
    out = folder / 'bag'
    assert cli('import-pr4dof', '--pose', str(folder / 'med_cart.txt'), '--joints',
               str(folder / 'med_qind.txt'), '--out', str(out)).returncode == 0
    run = replay_through_monitor(out, monitor_params=REPLAY_PARAMS)
    assert len(run.statuses) >= 140
    judged = [s for s in run.statuses if not math.isnan(s.det_jd)]
    assert judged and not run.statuses[-1].stop
    np.testing.assert_allclose(judged[-1].pose, poses[-1], atol=1e-9)


def test_motive_take_with_joint_log_replays_through_the_monitor(tmp_path, robot: Robot) -> None:
    """
    A 120 Hz take and the controller's 100 Hz actuator log of the same 2 s replay.

    The bag replays through the monitor, which judges the poses safe and follows the gap in the
    take.
    """
    t_take = np.arange(240) / RATE
    t_joint = np.arange(200) * 0.01
    poses = path_poses(240)
    take = tmp_path / 'take.csv'
    write_take(take, poses, gaps=(120,))
    joint_poses = np.column_stack([np.interp(t_joint, t_take, poses[:, i]) for i in range(4)])
    write_log(tmp_path / 'med_qind.txt', robot.inverse(joint_poses))
    out = tmp_path / 'bag'
    r = cli('import-motive', str(take), '--rigid-body', 'Platform', '--out', str(out),
            '--joints', str(tmp_path / 'med_qind.txt'))
    assert r.returncode == 0, r.stderr
    assert '/joint_states: 200 messages' in r.stdout
    stamps = [m.timestamp_ns for m in read_bag(out).messages]
    assert stamps == sorted(stamps)
    run = replay_through_monitor(out, monitor_params=REPLAY_PARAMS)
    judged = [s for s in run.statuses if not math.isnan(s.det_jd)]
    assert len(judged) >= 200
    assert not any(s.stop for s in judged[-100:])


def test_progress_bar_only_on_a_terminal() -> None:
    import io

    from pr_singularity_monitor.importers.common import Progress

    class Tty(io.StringIO):
        def isatty(self) -> bool:
            return True

    tty, pipe = Tty(), io.StringIO()
    for stream in (tty, pipe):
        p = Progress(1000, 'import-x', stream=stream)
        p.update(500)
        p.close()
    assert 'import-x [' in tty.getvalue() and '50.0%' in tty.getvalue()
    assert '100.0%' in tty.getvalue() and pipe.getvalue() == ''


def test_motive_import_streams_in_constant_memory(tmp_path) -> None:
    """
    Peak Python memory while importing 3x the frames stays about the same.

    The rows are streamed into the bag, not collected.
    """
    import tracemalloc

    from pr_singularity_monitor.importers import motive
    from pr_singularity_monitor.importers.common import Summary, write_whole

    peaks = []
    for n in (6_000, 18_000):
        take = tmp_path / f'take{n}.csv'
        write_take(take, path_poses(n))
        tracemalloc.start()
        _, frames = motive.frames(take, 'Platform', motive.Y_UP_TO_Z_UP, Summary())
        write_whole(tmp_path / f'bag{n}', frames, {})
        peaks.append(tracemalloc.get_traced_memory()[1])
        tracemalloc.stop()
    assert peaks[1] < 1.5 * peaks[0], peaks
