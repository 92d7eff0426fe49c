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

"""The trajectory simulator and the shipped SYNTHETIC bags."""

from __future__ import annotations

import copy
import dataclasses
import json
import math
import pathlib
import typing

import numpy as np
from pr_singularity_monitor.bagio import deserialize, read_bag
from pr_singularity_monitor.kinematics import Robot
from pr_singularity_monitor.paper import PUBLISHED_END_POSES, SAMPLE_PERIOD_S
from pr_singularity_monitor.sim.bags import make_bags, NOTICE, sha256
from pr_singularity_monitor.sim.physical import PhysicalModel, simulate
from pr_singularity_monitor.sim.trajectories import BY_NAME, TRAJECTORIES
import pytest

BAGS = pathlib.Path(__file__).resolve().parent.parent / 'bags'


def reference_indices(robot: Robot, name: str):
    return robot.indices(BY_NAME[name].poses())


@pytest.mark.parametrize('name', ['TT2', 'TT3', 'TT4'])
def test_singular_test_trajectories_cross_det_zero(robot: Robot, name: str) -> None:
    det = reference_indices(robot, name).det_jd
    assert det[0] > 0.015 and np.min(det) < 0 < np.max(det)


@pytest.mark.parametrize('name', ['TT1', 'TT5'])
def test_near_singular_test_trajectories_come_close(robot: Robot, name: str) -> None:
    ind = reference_indices(robot, name)
    assert np.all(ind.det_jd > 0)
    assert ind.omega_min_deg.min() < 0.1          # they cross an AC band (Omega ~ 0)


@pytest.mark.parametrize('name', ['TT6', 'TT7', 'TT8', 'TT9'])
def test_regular_test_trajectories_stay_clear(robot: Robot, name: str) -> None:
    ind = reference_indices(robot, name)
    assert np.abs(ind.det_jd).min() > 0.015 and ind.omega_min_deg.min() > 1.8


def test_verification_and_ac_trajectories_end_at_the_published_poses() -> None:
    for p in PUBLISHED_END_POSES:
        end = BY_NAME[p.name].poses()[-1]
        np.testing.assert_allclose(end, [p.x, p.z, math.radians(p.theta_deg),
                                         math.radians(p.psi_deg)], atol=1e-12)


def test_all_trajectories_are_reachable_and_sampled_at_0_1_s(robot: Robot) -> None:
    for spec in TRAJECTORIES:
        poses = spec.poses()
        assert len(poses) == spec.samples() == round(spec.duration_s / SAMPLE_PERIOD_S) + 1
        assert robot.reachable(poses).all(), spec.name


def test_simulation_is_deterministic_and_loses_control_below_the_hidden_limits(
        robot: Robot) -> None:
    model = PhysicalModel()
    a = simulate(robot, BY_NAME['TT2'].poses(), model, seed=7)
    b = simulate(robot, BY_NAME['TT2'].poses(), model, seed=7)
    np.testing.assert_array_equal(a.mocap_position, b.mocap_position)
    np.testing.assert_array_equal(a.q_encoder, b.q_encoder)
    ex = a.execution
    assert not ex.completed and ex.loss_cause == 'det_jd'
    k_loss = int(round(ex.loss_time_s / 0.01))
    ind = robot.indices(a.x_phys)
    assert abs(ind.det_jd[k_loss]) < model.loss_det_jd
    assert np.all(np.abs(ind.det_jd[:k_loss]) >= model.loss_det_jd)
    assert a.t_phys[-1] == pytest.approx(ex.loss_time_s + model.stop_delay_s, abs=0.011)


def test_mocap_noise_and_rates(robot: Robot) -> None:
    sim = simulate(robot, BY_NAME['TT6'].poses(), PhysicalModel(), seed=3)
    assert sim.execution.completed
    assert np.diff(sim.t_mocap).mean() == pytest.approx(1 / 120, rel=1e-6)
    assert np.diff(sim.t_encoder).mean() == pytest.approx(0.01, rel=1e-6)
    y = sim.mocap_position[:, 1]                  # true y is 0: only noise
    assert 0.2e-3 < np.std(y) < 0.3e-3
    q_err = sim.q_encoder - robot.inverse(np.column_stack(
        [np.interp(sim.t_encoder, sim.t_phys, sim.x_phys[:, i]) for i in range(4)]))
    # clearance: encoders and platform disagree a little
    assert np.max(np.abs(q_err)) < 2e-3


def test_shipped_bags_match_their_manifest() -> None:
    manifest = json.loads((BAGS / 'manifest.json').read_text())
    assert manifest['notice'] == NOTICE
    assert {b['name'] for b in manifest['bags']} == set(BY_NAME)
    for entry in manifest['bags']:
        folder = BAGS / entry['name']
        assert (folder / 'metadata.yaml').is_file()
        for name, digest in entry['files'].items():
            assert sha256(folder / name) == digest, f"{entry['name']}/{name} differs from manifest"
            assert (folder / name).stat().st_size < 20 * 1024 * 1024


REGENERATE_TOL = 1e-12      # numpy's SIMD paths differ between CPU makes by ~1e-15


def assert_same_values(fresh: typing.Any, shipped: typing.Any, where: str) -> None:
    """Walk two decoded messages field by field: floats within REGENERATE_TOL, the rest exact."""
    if dataclasses.is_dataclass(fresh):
        assert type(fresh).__name__ == type(shipped).__name__, where
        for field in dataclasses.fields(fresh):
            assert_same_values(getattr(fresh, field.name), getattr(shipped, field.name),
                               f'{where}.{field.name}')
    elif isinstance(fresh, np.ndarray):
        assert fresh.dtype == shipped.dtype and fresh.shape == shipped.shape, where
        if fresh.dtype.kind == 'f':
            np.testing.assert_allclose(fresh, shipped, rtol=0, atol=REGENERATE_TOL, err_msg=where)
        else:
            np.testing.assert_array_equal(fresh, shipped, err_msg=where)
    elif isinstance(fresh, float):
        assert abs(fresh - shipped) <= REGENERATE_TOL, f'{where}: {fresh!r} vs {shipped!r}'
    elif isinstance(fresh, (list, tuple)):
        assert len(fresh) == len(shipped), where
        for k, (a, b) in enumerate(zip(fresh, shipped)):
            assert_same_values(a, b, f'{where}[{k}]')
    else:
        assert fresh == shipped, f'{where}: {fresh!r} vs {shipped!r}'


def test_make_bags_regenerates_the_shipped_values(tmp_path: pathlib.Path) -> None:
    """
    Regenerated bags decode to the shipped values (floats within 1e-12, CPU-independent).

    Topics, message counts, stamps, strings and the manifest's other fields are exact; the
    files' hashes are not compared here (the bytes of a float differ between CPU makes):
    test_shipped_bags_match_their_manifest checks the shipped files against their hashes.
    """
    manifest = json.loads((BAGS / 'manifest.json').read_text())
    shipped = {b['name']: b for b in manifest['bags']}
    fresh = make_bags(tmp_path, names=['TT1', 'VT2'])
    assert [e['name'] for e in fresh['bags']] == ['TT1', 'VT2']
    for entry in fresh['bags']:
        name = entry['name']
        old = dict(shipped[name])
        assert set(entry.pop('files')) == set(old.pop('files'))
        truth, old_truth = entry['ground_truth'], old['ground_truth']
        for key in ('loss_time_s', 'recording_s'):       # rounded to 6 decimals in the manifest
            if old_truth[key] is None:
                assert truth[key] is None, (name, key)
            else:
                assert abs(truth.pop(key) - old_truth.pop(key)) <= 1.01e-6, (name, key)
        assert entry == old
        new_bag, old_bag = read_bag(tmp_path / name), read_bag(BAGS / name)
        assert new_bag.topics == old_bag.topics
        assert len(new_bag.messages) == len(old_bag.messages) == sum(old['messages'].values())
        for k, (a, b) in enumerate(zip(new_bag.messages, old_bag.messages)):
            assert (a.timestamp_ns, a.topic, a.msgtype) == (b.timestamp_ns, b.topic, b.msgtype), k
            assert_same_values(deserialize(a), deserialize(b), f'{name}#{k} {a.topic}')


def test_value_comparison_catches_a_changed_float() -> None:
    """The walker above fails on a difference beyond its tolerance (and passes within it)."""
    bag = read_bag(BAGS / 'TT1', topics=['/mocap/platform/pose'])
    msg = deserialize(bag.messages[0])
    near = copy.deepcopy(msg)
    near.pose.position.x += 1e-15
    assert_same_values(near, msg, 'near')
    far = copy.deepcopy(msg)
    far.pose.position.x += 1e-9
    with pytest.raises(AssertionError, match='position.x'):
        assert_same_values(far, msg, 'far')
    stamp = copy.deepcopy(msg)
    stamp.header.stamp.nanosec += 1
    with pytest.raises(AssertionError, match='nanosec'):
        assert_same_values(stamp, msg, 'stamp')


def test_bags_are_readable_by_foxglove_mcap() -> None:
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    mcap_file = next((BAGS / 'TT1').glob('*.mcap'))
    topics: dict[str, int] = {}
    first_pose = None
    with mcap_file.open('rb') as fh:
        reader = make_reader(fh, decoder_factories=[DecoderFactory()])
        for _, channel, _, msg in reader.iter_decoded_messages():
            topics[channel.topic] = topics.get(channel.topic, 0) + 1
            if first_pose is None and channel.topic == '/mocap/platform/pose':
                first_pose = msg
    manifest = json.loads((BAGS / 'manifest.json').read_text())
    entry = next(b for b in manifest['bags'] if b['name'] == 'TT1')
    assert topics == entry['messages']
    assert first_pose.header.frame_id == 'mocap'
    assert abs(first_pose.pose.position.z - 0.70) < 0.005
