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
rosbag2 (MCAP) reading and writing with rosbags; no rclpy.

Messages stay CDR bytes on read so that replay publishes exactly what was recorded.
"""

from __future__ import annotations

import os
import pathlib
import typing

import numpy as np
from rosbags.rosbag2 import Reader, ReaderError, StoragePlugin, Writer, WriterError
from rosbags.typesys import get_types_from_msg, get_typestore, Stores

TYPESTORE = get_typestore(Stores.ROS2_JAZZY)
POSE_TYPE = 'geometry_msgs/msg/PoseStamped'
JOINT_STATE_TYPE = 'sensor_msgs/msg/JointState'
PROTS_TYPE = 'pr_msgs/msg/PROTS'

# The layout of this project's bags: written by sim/bags.py and the importers, read by
# analysis/recording.py (one place, so that writer and reader cannot drift apart).
POSE_TOPIC = '/mocap/platform/pose'
JOINT_STATES_TOPIC = '/joint_states'
REFERENCE_TOPIC = '/reference/pose'
EXECUTION_TOPIC = '/trajectory/execution'
CONTROLLER_OTS_TOPIC = '/controller/ang_ots'
JOINT_NAMES = ('q13', 'q23', 'q33', 'q42')


MSG_PACKAGES = {'pr_msgs': 'PROTS.msg', 'pr_singularity_monitor_msgs': 'SingularityStatus.msg'}
"""Our interface packages and one file each holds: the builders' types, and our own."""
LEGACY_STATUS_PACKAGE = 'pr_msgs'
"""Before version 0.2 our SingularityStatus and SingularityLimits were in pr_msgs (the builders'
package name): bags recorded then (incident recordings) name them pr_msgs/msg/...; they are
registered under that name too, with the same definitions, so those bags stay readable."""


def _msg_dir(package: str) -> pathlib.Path | None:
    """
    Return a package's .msg folder.

    Installed (share/<package>/msg on AMENT_PREFIX_PATH) or, in a source checkout, beside this
    package.
    """
    probe = MSG_PACKAGES[package]
    for prefix in os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep):
        if prefix and (pathlib.Path(prefix) / f'share/{package}/msg/{probe}').is_file():
            return pathlib.Path(prefix) / f'share/{package}/msg'
    here = pathlib.Path(__file__).resolve().parents[2] / f'{package}/msg'
    return here if (here / probe).is_file() else None


def _register_pr_msgs() -> None:
    """
    Teach rosbags our interface types (the builders' PROTS and friends, our status).

    So that bags holding them can be written and read without rclpy.
    """
    types: dict = {}
    for package in MSG_PACKAGES:
        folder = _msg_dir(package)
        if folder is None:
            continue
        names = [package] + ([LEGACY_STATUS_PACKAGE] if package != LEGACY_STATUS_PACKAGE else [])
        for path in sorted(folder.glob('*.msg')):
            for name in names:
                types.update(get_types_from_msg(path.read_text(), f'{name}/msg/{path.stem}'))
    TYPESTORE.register(types)


_register_pr_msgs()


class BagError(Exception):
    """A bag that cannot be read (missing, truncated, corrupt, unknown types)."""


class TopicInfo(typing.NamedTuple):
    name: str
    msgtype: str
    count: int


class BagMessage(typing.NamedTuple):
    timestamp_ns: int   # recording (log) time
    topic: str
    msgtype: str
    rawdata: bytes      # CDR with encapsulation header, as rmw serialises it


class Bag(typing.NamedTuple):
    path: pathlib.Path
    topics: list[TopicInfo]
    messages: list[BagMessage]   # sorted by timestamp


def read_bag(path: str | pathlib.Path, topics: typing.Collection[str] = ()) -> Bag:
    """
    Every message of the bag (or of the given topics), fully read up front.

    Reading everything first means a truncated or corrupt bag fails here, with a clear
    BagError, before a single message is played.
    """
    path = pathlib.Path(path)
    if not path.exists():
        raise BagError(f'bag {path} does not exist')
    try:
        with Reader(path) as reader:
            known = {c.topic for c in reader.connections}
            unknown = sorted(set(topics) - known)
            if unknown:
                raise BagError(f"bag {path} has no topic(s) {', '.join(unknown)}; "
                               f"it has {', '.join(sorted(known))}")
            conns = [c for c in reader.connections if not topics or c.topic in topics]
            messages = [BagMessage(t, c.topic, c.msgtype, bytes(raw))
                        for c, t, raw in reader.messages(connections=conns)]
    except BagError:
        raise
    except (ReaderError, OSError, ValueError, KeyError, EOFError) as err:
        raise BagError(f'cannot read bag {path}: {err}') from err
    except Exception as err:  # noqa: BLE001 - a damaged MCAP file can fail deep in the parser
        raise BagError(f'cannot read bag {path} ({type(err).__name__}): {err}') from err
    messages.sort(key=lambda m: m.timestamp_ns)
    counts: dict[tuple[str, str], int] = {}
    for m in messages:
        counts[(m.topic, m.msgtype)] = counts.get((m.topic, m.msgtype), 0) + 1
    infos = [TopicInfo(c.topic, c.msgtype, counts.get((c.topic, c.msgtype), 0)) for c in conns]
    return Bag(path, sorted(infos), messages)


def deserialize(message: BagMessage) -> typing.Any:
    """Return the rosbags message object of a bag message."""
    return TYPESTORE.deserialize_cdr(message.rawdata, message.msgtype)


def _time(t_ns: int) -> typing.Any:
    Time = TYPESTORE.types['builtin_interfaces/msg/Time']
    return Time(sec=int(t_ns // 1_000_000_000), nanosec=int(t_ns % 1_000_000_000))


def pose_message(t_ns: int, frame_id: str, position: typing.Sequence[float],
                 quaternion: typing.Sequence[float]) -> typing.Any:
    """Return a rosbags geometry_msgs/PoseStamped (quaternion x, y, z, w)."""
    types = TYPESTORE.types
    header = types['std_msgs/msg/Header'](stamp=_time(t_ns), frame_id=frame_id)
    pos = types['geometry_msgs/msg/Point'](x=float(position[0]), y=float(position[1]),
                                           z=float(position[2]))
    ori = types['geometry_msgs/msg/Quaternion'](x=float(quaternion[0]), y=float(quaternion[1]),
                                                z=float(quaternion[2]), w=float(quaternion[3]))
    return types[POSE_TYPE](header=header, pose=types['geometry_msgs/msg/Pose'](position=pos,
                                                                                orientation=ori))


def joint_state_message(t_ns: int, names: typing.Sequence[str],
                        positions: typing.Sequence[float]) -> typing.Any:
    """Return a rosbags sensor_msgs/JointState with positions only."""
    types = TYPESTORE.types
    header = types['std_msgs/msg/Header'](stamp=_time(t_ns), frame_id='')
    return types[JOINT_STATE_TYPE](header=header, name=list(names),
                                   position=np.asarray(positions, dtype=np.float64),
                                   velocity=np.zeros(0), effort=np.zeros(0))


def write_bag(path: str | pathlib.Path,
              messages: typing.Iterable[tuple[int, str, str, typing.Any]],
              custom_data: dict[str, str] | None = None) -> None:
    """
    Write (timestamp_ns, topic, msgtype, rosbags message) tuples to a new MCAP bag.

    The messages may be a generator (written as they come, constant memory). custom_data goes into
    metadata.yaml (rosbag2's custom_data).
    """
    path = pathlib.Path(path)
    try:
        with Writer(path, version=9, storage_plugin=StoragePlugin.MCAP) as writer:
            for key, value in (custom_data or {}).items():
                writer.set_custom_data(key, value)
            conns: dict[str, typing.Any] = {}
            for t_ns, topic, msgtype, msg in messages:
                if topic not in conns:
                    conns[topic] = writer.add_connection(topic, msgtype, typestore=TYPESTORE)
                writer.write(conns[topic], int(t_ns), TYPESTORE.serialize_cdr(msg, msgtype))
    except WriterError as err:
        raise BagError(f'cannot write bag {path}: {err}') from err
