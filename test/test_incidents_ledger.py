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
Only the recorder's own records decide what it removes (issue 31 items 3 and 6).

Found by an outside review: a planted folder named to sort after the real incidents, holding a
600 MB sparse file (8 KB on disk), made size pruning delete every real incident, the one just
written included ("newest" judged by name, size by apparent size). Also: a hard link to the
token inside an incident folder was zipped, and a monitor shut down from OK left an incident
named UNKNOWN.
"""

from __future__ import annotations

import io
import os
import pathlib
import time
import urllib.request
import zipfile

from pr_singularity_monitor.incidents import recorder
from pr_singularity_monitor.nodes.incident_recorder import incident_reason, IncidentRecorderNode
from pr_singularity_monitor.nodes.qos import STOP_QOS
import pytest
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.serialization import serialize_message
from rosutil import overrides, WAIT_S
from std_msgs.msg import Bool

import test_dashboard_security

served = test_dashboard_security.served
PLANTED = ('incident_ZZZ', 'incident_99991231T235959.999Z_DET_BELOW_LIMIT')


def real_incident(root: pathlib.Path, ledger: recorder.Ledger, day: int,
                  size: int = 200_000) -> pathlib.Path:
    """Write an incident as the recorder does (a bag) and record it in the ledger."""
    t_ns = 1_797_000_000_000_000_000 + day * 86_400 * 10**9
    folder = root / recorder.incident_name(t_ns, 'DET_BELOW_LIMIT')
    recorder.write_incident(folder, [recorder.Sample(
        t_ns, '/singularity/stop', 'std_msgs/msg/Bool', serialize_message(Bool(data=True)))],
        {'reason': 'DET_BELOW_LIMIT'})
    (folder / 'pad.bin').write_bytes(os.urandom(size))       # real blocks
    ledger.add(folder)
    return folder


def plant(root: pathlib.Path, name: str, apparent: int = 600_000_000) -> pathlib.Path:
    """Plant a folder the recorder did not write: metadata and a sparse file of `apparent`."""
    folder = root / name
    folder.mkdir()
    (folder / 'metadata.yaml').write_text('x: 1\n')
    with open(folder / 'big.mcap', 'wb') as f:
        f.truncate(apparent)                                 # no blocks allocated
    return folder


def test_a_sparse_file_counts_the_blocks_it_holds(tmp_path) -> None:
    folder = plant(tmp_path, PLANTED[0])
    assert recorder.folder_size(folder) >= 600_000_000       # apparent
    assert recorder.disk_use(folder) < 1_000_000             # real: a few KB
    (folder / 'real.bin').write_bytes(os.urandom(300_000))
    assert 300_000 <= recorder.disk_use(folder) < 400_000


def test_planted_folders_never_make_the_recorder_delete_its_incidents(tmp_path) -> None:
    ledger = recorder.Ledger(tmp_path)
    real = [real_incident(tmp_path, ledger, day) for day in (1, 2, 3)]
    planted = [plant(tmp_path, name) for name in PLANTED]
    logs: list[str] = []
    # a bound the planted folders alone exceed by far (apparent size): only the recorder's own
    # incidents count, by their blocks; the two newest fit
    bound = recorder.disk_use(real[1]) + recorder.disk_use(real[2]) + 50_000
    removed = recorder.enforce_limit(tmp_path, bound, logs.append, recorder.Ledger(tmp_path),
                                     keep=real[2].name)
    assert removed == [real[0].name] and len(logs) == 1
    assert real[1].exists() and real[2].exists() and all(p.exists() for p in planted)
    assert sorted(recorder.foreign_folders(tmp_path, recorder.Ledger(tmp_path))) == \
        sorted(PLANTED)
    # a bound smaller than any one incident: the one just written stays, whatever its order
    removed = recorder.enforce_limit(tmp_path, 1, logs.append, recorder.Ledger(tmp_path),
                                     keep=real[2].name)
    assert removed == [real[1].name] and real[2].exists()
    assert all(p.exists() for p in planted)
    listed = {i['name']: i['recorded'] for i in recorder.listing(tmp_path)}
    assert listed == {real[2].name: True, PLANTED[0]: False, PLANTED[1]: False}


def test_a_full_disk_never_removes_what_the_recorder_did_not_write(tmp_path) -> None:
    ledger = recorder.Ledger(tmp_path)
    real = real_incident(tmp_path, ledger, 1)
    planted = plant(tmp_path, PLANTED[1], apparent=10**9)
    removed = recorder.make_room(tmp_path, 10**8, lambda _m: None, free=lambda _p: 0,
                                 ledger=ledger)
    assert removed == [] and real.exists() and planted.exists()     # hopeless: none removed
    free = iter([0, 0, 10**9])
    removed = recorder.make_room(tmp_path, 100_000, lambda _m: None,
                                 free=lambda _p: next(free), ledger=ledger)
    assert removed == [real.name] and planted.exists()


def test_a_folder_swapped_in_under_a_recorded_name_is_not_the_recorders(tmp_path) -> None:
    ledger = recorder.Ledger(tmp_path)
    real = real_incident(tmp_path, ledger, 1)
    keep = real_incident(tmp_path, ledger, 2)
    moved = tmp_path / 'elsewhere'
    real.rename(moved)
    swapped = plant(tmp_path, real.name, apparent=10)          # same name, another inode
    assert not recorder.Ledger(tmp_path).owns(swapped)
    assert recorder.enforce_limit(tmp_path, 1, lambda _m: None) == []
    assert swapped.exists() and keep.exists()


@pytest.mark.parametrize('content', [b'{not json', b'{"incidents": {"../x": {}}}',
                                     b'{"incidents": []}'])
def test_an_unreadable_ledger_removes_nothing_and_says_so(tmp_path, content: bytes) -> None:
    ledger = recorder.Ledger(tmp_path)
    olds = [real_incident(tmp_path, ledger, day) for day in (1, 2)]
    (tmp_path / recorder.LEDGER_NAME).write_bytes(content)
    broken = recorder.Ledger(tmp_path)
    assert 'unreadable' in broken.problem and broken.entries == {}
    assert recorder.enforce_limit(tmp_path, 1, lambda _m: None, broken) == []
    assert all(f.exists() for f in olds)


def test_the_ledger_is_private_and_kept_across_starts(tmp_path) -> None:
    ledger = recorder.Ledger(tmp_path)
    folder = real_incident(tmp_path, ledger, 1)
    path = tmp_path / recorder.LEDGER_NAME
    assert (os.stat(path).st_mode & 0o777) == 0o600
    again = recorder.Ledger(tmp_path)
    assert again.problem == '' and again.owns(folder)
    assert [f.name for f in again.own_folders()] == [folder.name]


def test_the_recorder_node_keeps_its_incident_and_reports_planted_folders(ros_context,
                                                                          tmp_path) -> None:
    root = tmp_path / 'incidents'
    root.mkdir()
    planted = [plant(root, name) for name in PLANTED]
    node = IncidentRecorderNode(context=ros_context, parameter_overrides=overrides({
        'incident_dir': str(root), 'incident_max_mb': 0.1}))
    published = []
    node.diag_pub.publish = published.append
    try:
        t0 = 1_797_000_000_000_000_000
        r = node.recorder
        r.on_stop(False, t0)
        for k in range(40):                       # 40 x 8 KiB: beyond the 0.1 MB bound
            r.add(recorder.Sample(t0 + k * 1_000_000, '/x', 'std_msgs/msg/Bool', b'\1' * 8192))
        r.on_stop(True, t0 + 40_000_000)
        node.on_timer(flush=True)
        assert len(node.written) == 1 and node.written[0].exists()   # kept: the newest
        assert recorder.disk_use(node.written[0]) > 100_000
        assert all(p.exists() for p in planted)
        report = published[-1].status[0]
        values = {kv.key: kv.value for kv in report.values}
        assert values['foreign_folders'] == '2' and report.level in (1, b'\x01')
        assert 'not written by this recorder' in report.message
    finally:
        node.destroy_node()


def test_hard_links_are_left_out_of_downloads(served, tmp_path) -> None:
    s = served()
    secret = tmp_path / 'dashboard_token'
    secret.write_text('the-secret-token\n')
    folder = s.root / 'incident_20261212T000000.000Z_DET_BELOW_LIMIT'
    folder.mkdir()
    (folder / 'metadata.yaml').write_text('ok: 1\n')
    (folder / 'data.mcap').write_bytes(b'\1' * 100)
    os.link(secret, folder / 'token')                        # a hard link: st_nlink 2
    req = urllib.request.Request(f'http://127.0.0.1:{s.port}/api/incidents/{folder.name}.zip',
                                 headers={'Host': s.host})
    with urllib.request.urlopen(req, timeout=5) as r:
        archive = zipfile.ZipFile(io.BytesIO(r.read()))
    names = sorted(archive.namelist())
    assert names == [f'{folder.name}/data.mcap', f'{folder.name}/metadata.yaml'], names
    assert b'the-secret' not in b''.join(archive.read(n) for n in names)


def stop_sample(t_ns: int, value: bool) -> recorder.Sample:
    return recorder.Sample(t_ns, '/singularity/stop', 'std_msgs/msg/Bool',
                           serialize_message(Bool(data=value)))


def test_a_last_word_stop_is_named_shutdown() -> None:
    t = 1_797_000_000_000_000_000
    last_word = [stop_sample(t - 50_000_000, False), stop_sample(t, True)]
    assert incident_reason(last_word, t, monitor_gone=True) == 'SHUTDOWN'
    assert incident_reason(last_word, t, monitor_gone=False) == 'UNKNOWN'   # still there
    alive = last_word + [stop_sample(t + 50_000_000, True)]                 # it goes on
    assert incident_reason(alive, t, monitor_gone=True) == 'UNKNOWN'


class LastWordMonitor(Node):
    """Stands in for a monitor shut down from OK: False at 20 Hz, then True once, then gone."""

    def __init__(self, context) -> None:
        super().__init__('fake_monitor', context=context)
        self.pub = self.create_publisher(Bool, '/singularity/stop', STOP_QOS)
        self.create_timer(0.05, lambda: self.pub.publish(Bool(data=False)))


def test_a_monitor_shut_down_from_ok_leaves_an_incident_named_shutdown(
        ros_context, tmp_path) -> None:
    root = tmp_path / 'incidents'
    fake = LastWordMonitor(ros_context)
    rec = IncidentRecorderNode(context=ros_context, parameter_overrides=overrides({
        'incident_dir': str(root), 'incident_post_s': 0.3, 'incident_pre_s': 0.5}))
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(fake)
    executor.add_node(rec)
    try:
        end = time.monotonic() + WAIT_S
        while rec.recorder.stopped is not False and time.monotonic() < end:
            executor.spin_once(timeout_sec=0.01)
        assert rec.recorder.stopped is False
        fake.pub.publish(Bool(data=True))         # the last word ...
        fake.pub.wait_for_all_acked()
        executor.remove_node(fake)
        fake.destroy_node()                       # ... and gone
        end = time.monotonic() + WAIT_S
        while not rec.written and time.monotonic() < end:
            executor.spin_once(timeout_sec=0.01)
        assert [f.name.rsplit('_', 1)[-1] for f in rec.written] == ['SHUTDOWN'], rec.written
    finally:
        executor.shutdown()
        rec.destroy_node()


def test_a_duplicate_host_header_gets_400(served) -> None:
    s = served()
    s.feed()
    for hosts in ([s.host, s.host], [s.host, 'evil.example:80'], ['evil.example:80', s.host]):
        head = ''.join(f'Host: {h}\r\n' for h in hosts)
        answer = s.raw(f'GET /api/status HTTP/1.1\r\n{head}\r\n'.encode())
        assert answer.startswith(b'HTTP/1.1 400') and b'"state"' not in answer, answer[:80]
    assert s.request('GET', '/api/status')[0] == 200          # one Host: served
