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

"""A recorded trajectory (rosbag2 MCAP) as arrays in robot coordinates."""

from __future__ import annotations

import json
import pathlib
import typing

import numpy as np

from ..bagio import (BagError, CONTROLLER_OTS_TOPIC, deserialize, EXECUTION_TOPIC,
                     JOINT_NAMES, JOINT_STATE_TYPE, JOINT_STATES_TOPIC, POSE_TOPIC, POSE_TYPE,
                     PROTS_TYPE, read_bag, REFERENCE_TOPIC)
from ..monitoring.pose_input import InputError, joint_lengths, platform_pose, Transform


class Recording(typing.NamedTuple):
    """Times in seconds from the bag's first message."""

    name: str
    path: pathlib.Path
    t_pose: np.ndarray          # (M,)
    x_pose: np.ndarray          # (M, 4) measured O_m pose (x, z m; theta, psi rad)
    y_offset: np.ndarray        # (M,) m
    off_model_rad: np.ndarray   # (M,)
    t_ref: np.ndarray           # (N,) reference sample times, empty without a reference
    x_ref: np.ndarray           # (N, 4)
    t_joint: np.ndarray         # (K,)
    q_joint: np.ndarray         # (K, 4) m
    execution: dict[str, typing.Any] | None   # the controller's end-of-trajectory report
    rejected: int               # pose messages that could not be converted
    t_controller: np.ndarray = np.zeros(0)        # (C,) the controller's online Omega (PROTS)
    omega_controller: np.ndarray = np.zeros((0, 6))   # (C, 6) deg, pairs 12 13 14 23 24 34


def _poses(messages: list, transform_in: Transform) -> tuple[np.ndarray, ...]:
    t, x, y, off = [], [], [], []
    rejected = 0
    identity = Transform.identity()
    for m in messages:
        msg = deserialize(m)
        p, o = msg.pose.position, msg.pose.orientation
        try:
            pose = platform_pose((p.x, p.y, p.z), (o.x, o.y, o.z, o.w), transform_in, identity)
        except InputError:
            rejected += 1
            continue
        t.append(m.timestamp_ns)
        x.append(pose.x)
        y.append(pose.y_offset)
        off.append(pose.off_model_rad)
    return (np.array(t, dtype=np.int64), np.array(x).reshape(-1, 4), np.array(y), np.array(off),
            rejected)


def load_recording(path: str | pathlib.Path, *, pose_topic: str = POSE_TOPIC,
                   mocap_to_base: Transform | None = None) -> Recording:
    """Read a bag; BagError if it lacks the pose topic or cannot be read."""
    bag = read_bag(path)
    by_topic: dict[str, list] = {}
    for m in bag.messages:
        by_topic.setdefault(m.topic, []).append(m)
    poses = [m for m in by_topic.get(pose_topic, []) if m.msgtype == POSE_TYPE]
    if not poses:
        raise BagError(f'bag {bag.path} has no {POSE_TYPE} messages on {pose_topic}')
    t0 = bag.messages[0].timestamp_ns
    tp, xp, yp, offp, rejected = _poses(poses, mocap_to_base or Transform.identity())
    refs = [m for m in by_topic.get(REFERENCE_TOPIC, []) if m.msgtype == POSE_TYPE]
    tr, xr, _, _, _ = _poses(refs, Transform.identity())
    tj, qj = [], []
    for m in by_topic.get(JOINT_STATES_TOPIC, []):
        if m.msgtype != JOINT_STATE_TYPE:
            continue
        msg = deserialize(m)
        try:
            qj.append(joint_lengths(list(msg.name), list(msg.position), JOINT_NAMES))
            tj.append(m.timestamp_ns)
        except InputError:
            continue
    execution = None
    for m in by_topic.get(EXECUTION_TOPIC, []):
        try:
            execution = json.loads(deserialize(m).data)
        except (ValueError, AttributeError):
            execution = None
    tc, oc = [], []
    for m in by_topic.get(CONTROLLER_OTS_TOPIC, []):
        if m.msgtype == PROTS_TYPE:
            tc.append(m.timestamp_ns)
            oc.append(np.asarray(deserialize(m).ots_ang, dtype=float))
    return Recording(
        t_controller=(np.array(tc, dtype=np.int64) - t0) * 1e-9,
        omega_controller=np.array(oc).reshape(-1, 6),
        name=bag.path.name, path=bag.path,
        t_pose=(tp - t0) * 1e-9, x_pose=xp, y_offset=yp, off_model_rad=offp,
        t_ref=(np.array(tr, dtype=np.int64) - t0) * 1e-9, x_ref=xr,
        t_joint=(np.array(tj, dtype=np.int64) - t0) * 1e-9, q_joint=np.array(qj).reshape(-1, 4),
        execution=execution, rejected=rejected,
    )
