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
The incident recorder: the rising-edge rule, the window, the disk bound (pure), a replayed stop.

The replayed stop (shipped SYNTHETIC bag TT2) leaves one bag with the expected window, read by
rosbags and Foxglove's mcap reader, which replays through the monitor to the same stop.
"""

from __future__ import annotations

import math
import pathlib

from mcap.reader import make_reader
import numpy as np
from pr_singularity_monitor.bagio import deserialize, read_bag
from pr_singularity_monitor.incidents import recorder
from pr_singularity_monitor.nodes.incident_recorder import IncidentRecorderNode
import pytest
from rclpy.parameter import Parameter
from rosutil import DEEP, PATIENT, replay_on_fake_clock, STALL_PROOF

BAGS = pathlib.Path(__file__).resolve().parents[1] / 'bags'
RELAXED = {**STALL_PROOF, **PATIENT, **DEEP}   # no stall, slow discovery or backlog is stale
"""A stall of this shared machine must not stop the replay first: the stop under test is the
trajectory's own."""


def sample(t_s: float, topic: str = '/x') -> recorder.Sample:
    return recorder.Sample(int(t_s * 1e9), topic, 'std_msgs/msg/Bool', b'')


def test_only_a_rising_edge_after_a_clear_flag_is_an_incident() -> None:
    r = recorder.Recorder(pre_s=1.0, post_s=0.5)
    assert r.on_stop(True, 0) is None               # the start-up stop
    assert r.on_stop(True, 1) is None
    assert r.on_stop(False, 2) is None
    inc = r.on_stop(True, int(3e9))
    assert inc is not None and inc.due_ns == int(3.5e9)
    assert r.on_stop(True, int(3.1e9)) is None      # still stopped: the same incident
    assert r.due(int(3.4e9)) == [] and r.due(int(3.5e9)) == [inc]


def test_the_window_and_the_ring_buffer() -> None:
    r = recorder.Recorder(pre_s=1.0, post_s=0.5)
    r.on_stop(False, 0)
    for k in range(100):                             # 10 s at 10 Hz
        r.add(sample(k * 0.1))
    inc = r.on_stop(True, int(9.0e9))
    for k in range(100, 120):
        r.add(sample(k * 0.1))
    got = [s.t_ns / 1e9 for s in r.window(inc)]
    assert got[0] == pytest.approx(8.0) and got[-1] == pytest.approx(9.5)
    assert min(s.t_ns for s in r.buffer) >= int(7.0e9) - 1     # older samples were dropped


def test_disk_bound_removes_the_oldest(tmp_path) -> None:
    ledger = recorder.Ledger(tmp_path)
    for k, size in enumerate((400_000, 400_000, 400_000)):
        folder = tmp_path / f'incident_2026121{k}T000000.000Z_DET_BELOW_LIMIT'
        folder.mkdir()
        (folder / 'metadata.yaml').write_text('x')
        (folder / 'data.mcap').write_bytes(b'\1' * size)
        ledger.add(folder)                             # written by the recorder
    logged: list[str] = []
    removed = recorder.enforce_limit(tmp_path, 1_000_000, logged.append)
    assert removed == ['incident_20261210T000000.000Z_DET_BELOW_LIMIT'] and len(logged) == 1
    names = [i['name'] for i in recorder.listing(tmp_path)]
    assert names == ['incident_20261212T000000.000Z_DET_BELOW_LIMIT',
                     'incident_20261211T000000.000Z_DET_BELOW_LIMIT']
    assert recorder.listing(tmp_path)[0]['reason'] == 'DET_BELOW_LIMIT'
    assert recorder.incident_name(0, 'DET_BELOW_LIMIT|OMEGA_BELOW_LIMIT') == \
        'incident_19700101T000000.000Z_DET_BELOW_LIMIT-OMEGA_BELOW_LIMIT'


def record_replay(bag: pathlib.Path, incident_dir: pathlib.Path) -> list[pathlib.Path]:
    """
    Replay bag (restamped) through a monitor with the incident recorder beside it.

    On the fake clock (rosutil.replay_on_fake_clock: every message at its due time, every
    timer at its period, however busy this machine is). It runs until the post window has
    passed; returns the incident folders written.
    """
    made: list[IncidentRecorderNode] = []

    def recorder_node(context) -> list:
        made.append(IncidentRecorderNode(context=context, parameter_overrides=[
            Parameter('incident_dir', value=str(incident_dir))]))
        return made

    replay_on_fake_clock(bag, monitor_params=RELAXED, extra_nodes=recorder_node,
                         topics=('/mocap/platform/pose', '/joint_states'), drain_s=2.5,
                         on_end=lambda: made[0].on_timer(flush=True))
    return list(made[0].written)


def first_stop_after_clear(statuses) -> object:
    cleared = False
    for s in statuses:
        if not s.stop:
            cleared = True
        elif cleared:
            return s
    raise AssertionError('no stop after a clear flag')


def test_a_replayed_stop_leaves_one_incident_that_replays_to_the_same_stop(tmp_path) -> None:
    written = record_replay(BAGS / 'TT2', tmp_path / 'incidents')
    folders = sorted((tmp_path / 'incidents').glob('incident_*'))
    assert len(written) == 1 and folders == written, folders
    folder = folders[0]
    assert 'BELOW_LIMIT' in folder.name
    bag = read_bag(folder)
    topics = {t.name for t in bag.topics}
    assert {'/mocap/platform/pose', '/joint_states', '/singularity/status',
            '/singularity/stop'} <= topics
    stops = [(m.timestamp_ns, deserialize(m).data) for m in bag.messages
             if m.topic == '/singularity/stop']
    rise = next(t for (t, v), (_, before) in zip(stops[1:], stops) if v and not before)
    times = np.array([m.timestamp_ns for m in bag.messages])
    assert (rise - times[0]) / 1e9 == pytest.approx(5.0, abs=0.05)      # incident_pre_s
    assert times[-1] <= rise + 2.0e9 + 1                                 # incident_post_s
    with open(next(folder.glob('*.mcap')), 'rb') as fh:                  # Foxglove's reader
        assert sum(1 for _ in make_reader(fh).iter_messages()) == len(bag.messages)
    recorded = first_stop_after_clear(
        [deserialize(m) for m in bag.messages if m.topic == '/singularity/status'])
    again = replay_on_fake_clock(folder, monitor_params=RELAXED,
                                 topics=('/mocap/platform/pose', '/joint_states'))
    replayed = first_stop_after_clear(again.statuses)
    np.testing.assert_allclose(replayed.pose, recorded.pose, atol=1e-12)  # the same sample
    assert replayed.reason == recorded.reason and replayed.reason & 3
    assert not math.isnan(replayed.det_jd)
