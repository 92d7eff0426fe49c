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
Write the simulated executions as rosbag2 MCAP bags plus a manifest (`make-bags`).

Each bag holds the mocap pose, the encoder joint states, the reference trajectory and one
execution message; the manifest records how each was made and its ground truth (where control
was lost). Everything is SYNTHETIC, produced by sim.physical, and reproducible: bit for bit
on one machine, to ~1e-15 across CPU makes (numpy's SIMD paths), so the hashes are per machine.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import pathlib
import shutil
import typing

from .physical import PhysicalModel, simulate, Simulated
from .trajectories import TRAJECTORIES, TrajectorySpec
from ..bagio import (EXECUTION_TOPIC, JOINT_NAMES, joint_state_message, JOINT_STATE_TYPE,
                     JOINT_STATES_TOPIC, pose_message, POSE_TOPIC, POSE_TYPE, REFERENCE_TOPIC,
                     TYPESTORE, write_bag)
from ..kinematics import quaternion_from_angles, Robot

STRING_TYPE = 'std_msgs/msg/String'
MOCAP_FRAME = 'mocap'
BASE_FRAME = 'base_link'
T0_NS = 1_767_225_600 * 1_000_000_000        # 2026-01-01T00:00:00Z, fixed for reproducibility
BASE_SEED = 20_260_101
MANIFEST = 'manifest.json'
NOTICE = ('SYNTHETIC: produced by pr_singularity_monitor.sim (a model of the robot), '
          'not recorded on the real 3UPS+RPU robot')


def execution_record(spec: TrajectorySpec, sim: Simulated) -> dict[str, typing.Any]:
    """Return what the robot's controller reports at the end of a trajectory (JSON in the bag)."""
    ex = sim.execution
    return {
        'trajectory': spec.name,
        'result': 'complete' if ex.completed else 'stopped',
        'stopped_at_sample': ex.loss_sample,
        'reference_samples': spec.samples(),
    }


def bag_messages(spec: TrajectorySpec, sim: Simulated) -> list[tuple[int, str, str, typing.Any]]:
    """Every message of one bag, sorted by time."""
    def ns(t: float) -> int:
        return T0_NS + int(round(t * 1e9))

    out = []
    for t, pos, quat in zip(sim.t_mocap, sim.mocap_position, sim.mocap_quaternion):
        out.append((ns(t), POSE_TOPIC, POSE_TYPE, pose_message(ns(t), MOCAP_FRAME, pos, quat)))
    for t, q in zip(sim.t_encoder, sim.q_encoder):
        out.append((ns(t), JOINT_STATES_TOPIC, JOINT_STATE_TYPE,
                    joint_state_message(ns(t), JOINT_NAMES, q)))
    quats = quaternion_from_angles(sim.x_ref[:, 2], sim.x_ref[:, 3])
    for t, x, quat in zip(sim.t_ref, sim.x_ref, quats):
        out.append((ns(t), REFERENCE_TOPIC, POSE_TYPE,
                    pose_message(ns(t), BASE_FRAME, (x[0], 0.0, x[1]), quat)))
    end = ns(max(sim.execution.stop_time_s, float(sim.t_ref[-1]))) + 1
    text = json.dumps(execution_record(spec, sim), sort_keys=True)
    out.append((end, EXECUTION_TOPIC, STRING_TYPE, TYPESTORE.types[STRING_TYPE](data=text)))
    out.sort(key=lambda m: (m[0], m[1]))
    return out


def sha256(path: pathlib.Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def make_bag(out_dir: pathlib.Path, spec: TrajectorySpec, robot: Robot, model: PhysicalModel,
             seed: int) -> dict[str, typing.Any]:
    """Simulate and write one bag (replacing any old one); return its manifest entry."""
    sim = simulate(robot, spec.poses(), model, seed)
    path = out_dir / spec.name
    if path.exists():
        shutil.rmtree(path)
    write_bag(path, bag_messages(spec, sim))
    ex = sim.execution
    return {
        'name': spec.name,
        'family': spec.family,
        'paper': spec.paper,
        'reference': {'start': list(spec.start), 'end': list(spec.end),
                      'duration_s': spec.duration_s, 'ellipse_height_m': spec.ellipse_height_m,
                      'sequential': spec.sequential, 'samples': spec.samples(),
                      'units': 'x, z in m; theta, psi in deg'},
        'seed': seed,
        'ground_truth': {'completed': ex.completed,
                         'loss_time_s': (None if ex.loss_time_s is None
                                         else round(float(ex.loss_time_s), 6)),
                         'loss_sample': ex.loss_sample, 'loss_cause': ex.loss_cause,
                         'recording_s': round(float(ex.stop_time_s), 6)},
        'messages': {POSE_TOPIC: len(sim.t_mocap), JOINT_STATES_TOPIC: len(sim.t_encoder),
                     REFERENCE_TOPIC: len(sim.t_ref), EXECUTION_TOPIC: 1},
        'files': {p.name: sha256(p) for p in sorted(path.glob('*.mcap'))},
    }


def make_bags(out_dir: str | pathlib.Path, robot: Robot | None = None,
              model: PhysicalModel | None = None,
              names: typing.Collection[str] = ()) -> dict[str, typing.Any]:
    """Write the bags (all, or the named ones) and the manifest; return the manifest."""
    out = pathlib.Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    robot = robot or Robot.default()
    model = model or PhysicalModel()
    entries = []
    for index, spec in enumerate(TRAJECTORIES):
        if names and spec.name not in names:
            continue
        entries.append(make_bag(out, spec, robot, model, BASE_SEED + index))
    manifest = {
        'notice': NOTICE,
        'generator': 'python -m pr_singularity_monitor make-bags',
        'geometry': robot.geometry.name,
        'physical_model': dataclasses.asdict(model),
        'topics': {POSE_TOPIC: f"{POSE_TYPE}, 120 Hz, frame '{MOCAP_FRAME}' = base frame",
                   JOINT_STATES_TOPIC: f'{JOINT_STATE_TYPE}, 100 Hz, names {list(JOINT_NAMES)}',
                   REFERENCE_TOPIC: f"{POSE_TYPE}, 10 Hz, frame '{BASE_FRAME}'",
                   EXECUTION_TOPIC: f'{STRING_TYPE}, one JSON message at the end'},
        'bags': entries,
    }
    if not names:
        (out / MANIFEST).write_text(json.dumps(manifest, indent=2, sort_keys=True) + '\n')
    return manifest


def load_manifest(bag_dir: str | pathlib.Path) -> dict[str, typing.Any]:
    return json.loads((pathlib.Path(bag_dir) / MANIFEST).read_text())


def is_synthetic(bag: pathlib.Path) -> bool:
    """Tell whether the bag folder is listed in a manifest of this simulator beside it."""
    manifest = bag.parent / MANIFEST
    try:
        data = json.loads(manifest.read_text())
    except (OSError, ValueError):
        return False
    return data.get('notice') == NOTICE and any(b.get('name') == bag.name
                                                for b in data.get('bags', []))
