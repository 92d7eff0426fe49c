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
The incident recorder when things go wrong (issue 19).

A stale-input stop is named STALE_INPUT (from the monitor's /diagnostics: it publishes no
status while its inputs are silent), a full disk (a 1 MiB tmpfs) prunes the oldest incidents
and retries once, then reports the loss in /diagnostics and on the dashboard, names written are
of a safe alphabet, and a stop topic that falls silent is noted.
"""

from __future__ import annotations

import os
import pathlib
import random
import subprocess
import time

import numpy as np
from pr_singularity_monitor.incidents import recorder
from pr_singularity_monitor.kinematics import Robot
from pr_singularity_monitor.nodes.dashboard import DashboardNode
from pr_singularity_monitor.nodes.incident_recorder import IncidentRecorderNode
from pr_singularity_monitor.nodes.monitor import MonitorNode
from pr_singularity_monitor.nodes.qos import STOP_QOS
import pytest
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rosutil import overrides, Probe, WAIT_S
from std_msgs.msg import Bool
import yaml

SAFE = np.array([0.1, 0.7, 0.0, 0.0])
TIMEOUT_S = 2.0
"""Input timeouts of the stale-input test: the stop it is about comes from them once the inputs
fall silent; a stall of this process that long is not to be expected even beside
tools/cpu-load's 8 busy processes on 2 cores, so the start-up stop clears by itself first (no
reset to fall back on: a stale stop there fails the test)."""
RELAXED = {'pose_timeout_s': TIMEOUT_S, 'joint_state_timeout_s': TIMEOUT_S,
           'max_sample_age_s': 0.0, 'max_stamp_skew_s': 0.5, 'reset_window_s': 0.2}


def metadata_reason(folder: pathlib.Path) -> str:
    meta = yaml.safe_load((folder / 'metadata.yaml').read_text())
    return meta['rosbag2_bagfile_information']['custom_data']['reason']


def test_a_stale_input_stop_is_named_stale_input(ros_context, tmp_path, robot: Robot) -> None:
    monitor = MonitorNode(context=ros_context, parameter_overrides=overrides(
        {'state_file': str(tmp_path / 'state.json'), **RELAXED}))
    rec = IncidentRecorderNode(context=ros_context, parameter_overrides=overrides({
        'incident_dir': str(tmp_path / 'incidents'), 'incident_pre_s': 1.0,
        'incident_post_s': 1.5}))
    probe = Probe(ros_context)
    executor = SingleThreadedExecutor(context=ros_context)
    for node in (monitor, rec, probe):
        executor.add_node(node)
    q = robot.inverse(SAFE)[0]
    try:
        cleared = False
        next_send = time.monotonic()
        end = time.monotonic() + WAIT_S
        while time.monotonic() < end and not cleared:       # a clean stretch clears the stop
            executor.spin_once(timeout_sec=0.002)
            if time.monotonic() >= next_send:
                stamp = time.time_ns()
                probe.send_joints(q, stamp)
                probe.send_pose(SAFE, stamp)
                next_send = time.monotonic() + 0.01
            cleared = probe.last_stop() is False and rec.recorder.stopped is False
        assert cleared, 'the monitor never cleared its start-up stop'
        stopped_at = time.monotonic()                       # the inputs fall silent
        while time.monotonic() < stopped_at + TIMEOUT_S + WAIT_S and not rec.written:
            executor.spin_once(timeout_sec=0.01)
        assert len(rec.written) == 1, rec.written
        folder = rec.written[0]
        assert folder.name.endswith('_STALE_INPUT') or '_STALE_INPUT-' in folder.name, \
            folder.name
        assert 'UNKNOWN' not in folder.name and 'STALE_INPUT' in metadata_reason(folder)
        assert recorder.SAFE_NAME.match(folder.name)
    finally:
        executor.shutdown()
        for node in (probe, rec, monitor):
            node.destroy_node()


def test_names_written_are_of_a_safe_alphabet() -> None:
    rng = random.Random(7)
    alphabet = '<>"\'/\\&;|$`. \n\t%{}()*?!~#:' + 'ABCxyz019_-' + '\u00e9\u202e\u0000'
    for _ in range(500):
        reason = ''.join(rng.choice(alphabet) for _ in range(rng.randint(0, 120)))
        name = recorder.incident_name(rng.randint(0, 4_000_000_000) * 10**9, reason)
        assert recorder.SAFE_NAME.match(name), (reason, name)
    assert recorder.incident_name(0, '<script>') == 'incident_19700101T000000.000Z_script'


@pytest.fixture()
def tiny_disk(tmp_path):
    """Mount a 1 MiB tmpfs (root only; CI runs as root), always unmounted."""
    if os.geteuid() != 0:
        pytest.skip('mounting a tmpfs needs root')
    mount = tmp_path / 'disk'
    mount.mkdir()
    subprocess.run(['mount', '-t', 'tmpfs', '-o', 'size=1m', 'tmpfs', str(mount)], check=True)
    try:
        yield mount
    finally:
        subprocess.run(['umount', '-l', str(mount)], check=False)


def old_incident(root: pathlib.Path, day: int, size: int) -> pathlib.Path:
    """Make an incident folder as the recorder leaves it: written, and in its ledger."""
    folder = root / f'incident_202612{day:02d}T000000.000Z_DET_BELOW_LIMIT'
    folder.mkdir()
    (folder / 'metadata.yaml').write_text('x: 1\n')
    (folder / 'data.mcap').write_bytes(b'\1' * size)
    recorder.Ledger(root).add(folder)
    return folder


def stop_incident(node: IncidentRecorderNode, payload_bytes: int, t0_ns: int) -> None:
    """Feed the recorder a clear flag, payload_bytes of samples and a stop; write it now."""
    r = node.recorder
    r.on_stop(False, t0_ns)
    chunk = 8192
    for k in range(payload_bytes // chunk):
        r.add(recorder.Sample(t0_ns + k * 1_000_000, '/x', 'std_msgs/msg/Bool', b'\1' * chunk))
    r.on_stop(True, t0_ns + (payload_bytes // chunk) * 1_000_000)
    node.on_timer(flush=True)


def test_a_full_disk_prunes_the_oldest_and_retries_then_reports_a_loss(ros_context,
                                                                       tiny_disk) -> None:
    olds = [old_incident(tiny_disk, day, 280_000) for day in (10, 11, 12)]
    node = IncidentRecorderNode(context=ros_context, parameter_overrides=overrides({
        'incident_dir': str(tiny_disk)}))
    published = []
    node.diag_pub.publish = published.append
    dashboard = DashboardNode(context=ros_context, parameter_overrides=overrides({
        'port': 0, 'token_file': str(tiny_disk.parent / 'token')}))
    try:
        stop_incident(node, 300_000, 1_797_000_000_000_000_000)
        assert len(node.written) == 1 and node.written[0].is_dir() and not node.lost
        assert not olds[0].exists() and olds[2].exists()            # the oldest went first
        assert node.pruned_for_space >= 1
        assert any(f.suffix == '.mcap' for f in node.written[0].iterdir())
        # an incident larger than the whole disk: nothing to gain by pruning; lost, reported
        stop_incident(node, 1_500_000, 1_797_000_100_000_000_000)
        assert len(node.written) == 1 and len(node.lost) == 1
        assert node.written[0].is_dir() and olds[2].exists()       # nothing removed in vain
        assert not (tiny_disk / node.lost[0]).exists()             # no half-written folder
        report = published[-1].status[0]
        assert report.level == b'\x02' or report.level == 2
        assert 'LOST' in report.message and node.lost[0] in report.message
        dashboard.on_diagnostics(published[-1])                    # and the page is told
        shown = dashboard.state.snapshot()['recorder']
        assert shown['level'] == 'ERROR' and 'LOST' in shown['message']
    finally:
        dashboard.destroy_node()
        node.destroy_node()


class StopPublisher(Node):
    def __init__(self, context) -> None:
        super().__init__('fake_monitor', context=context)
        self.pub = self.create_publisher(Bool, '/singularity/stop', STOP_QOS)
        self.sending = True
        self.create_timer(0.05, lambda: self.sending and self.pub.publish(Bool(data=False)))


def test_a_silent_stop_topic_is_noted(ros_context, tmp_path) -> None:
    fake = StopPublisher(ros_context)
    rec = IncidentRecorderNode(context=ros_context, parameter_overrides=overrides({
        'incident_dir': str(tmp_path / 'incidents')}))
    published = []
    rec.diag_pub.publish = published.append
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(fake)
    executor.add_node(rec)
    try:
        end = time.monotonic() + WAIT_S
        while rec.recorder.stopped is None and time.monotonic() < end:
            executor.spin_once(timeout_sec=0.01)
        rec.stop_silent = False
        assert rec.recorder.stopped is False
        fake.sending = False
        end = time.monotonic() + WAIT_S
        while not rec.stop_silent and time.monotonic() < end:
            executor.spin_once(timeout_sec=0.01)
        assert rec.stop_silent and rec.stop_deadline_missed >= 1
        rec.publish_diagnostics()
        assert 'silent' in published[-1].status[0].message
        fake.sending = True
        end = time.monotonic() + WAIT_S
        while rec.stop_silent and time.monotonic() < end:
            executor.spin_once(timeout_sec=0.01)
        assert not rec.stop_silent
    finally:
        executor.shutdown()
        rec.destroy_node()
        fake.destroy_node()


def test_make_room_removes_only_what_is_needed(tmp_path) -> None:
    olds = [old_incident(tmp_path, day, 1000) for day in (1, 2, 3, 4)]
    free = iter([10, 10, 20, 5000, 5000])           # the first: can pruning help at all
    removed = recorder.make_room(tmp_path, 100, lambda _m: None, free=lambda _p: next(free))
    assert removed == [olds[0].name, olds[1].name] and olds[2].exists()
    assert recorder.make_room(tmp_path, 10**9, lambda _m: None, free=lambda _p: 0) == []
    assert olds[2].exists() and olds[3].exists()            # hopeless: nothing removed
