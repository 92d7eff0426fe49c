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
Fault injection for replays: drop, delay, duplicate, reorder, freeze, NaN-corrupt messages.

Pure transformation of a bag's message list (used by the replay node's `faults` parameter and
by the fault-injection tests). Spec: "KIND:TOPIC:START_S:DURATION_S", ';'-separated, times from
the first message of the bag. Kinds:
- drop: the topic's messages in the window are not sent (a mocap cut-out);
- delay: they are sent DURATION_S late, all at once, stamps unchanged;
- duplicate: each is sent twice (the repeat carries the same stamp);
- reorder: consecutive pairs are swapped (stamps go backwards);
- freeze: each is replaced by the first one of the window (same stamp and content);
- nan: PoseStamped position.x / JointState position[0] becomes NaN.
"""

from __future__ import annotations

import math
import typing

import numpy as np

from ..bagio import BagMessage, deserialize, JOINT_STATE_TYPE, POSE_TYPE, TYPESTORE

KINDS = ('drop', 'delay', 'duplicate', 'reorder', 'freeze', 'nan')


class Fault(typing.NamedTuple):
    kind: str
    topic: str
    start_s: float
    duration_s: float


class FaultSpecError(ValueError):
    """A fault specification that cannot be parsed."""


def parse_faults(text: str) -> list[Fault]:
    """'nan:/mocap/platform/pose:2.0:0.1;drop:/joint_states:5:0.3' -> [Fault, Fault]."""
    out = []
    for item in filter(None, (s.strip() for s in text.split(';'))):
        parts = item.split(':')
        if len(parts) != 4 or parts[0] not in KINDS:
            raise FaultSpecError(f"fault '{item}' is not KIND:TOPIC:START_S:DURATION_S with KIND "
                                 f"in {', '.join(KINDS)}")
        try:
            start, duration = float(parts[2]), float(parts[3])
        except ValueError as err:
            raise FaultSpecError(f"fault '{item}': start and duration must be numbers") from err
        if not (math.isfinite(start) and math.isfinite(duration) and start >= 0 and duration > 0):
            raise FaultSpecError(f"fault '{item}': need start >= 0 and duration > 0")
        out.append(Fault(parts[0], parts[1], start, duration))
    return out


def _corrupt(message: BagMessage) -> BagMessage:
    msg = deserialize(message)
    if message.msgtype == POSE_TYPE:
        msg.pose.position.x = float('nan')
    elif message.msgtype == JOINT_STATE_TYPE and len(msg.position):
        position = np.array(msg.position, dtype=np.float64)
        position[0] = np.nan
        msg.position = position
    else:
        raise FaultSpecError(f'nan fault does not know how to corrupt {message.msgtype}')
    raw = bytes(TYPESTORE.serialize_cdr(msg, message.msgtype))
    return message._replace(rawdata=raw)


def apply_faults(messages: typing.Sequence[BagMessage],
                 faults: typing.Iterable[Fault]) -> list[BagMessage]:
    """Return the messages with each fault applied, re-sorted by (new) send time."""
    out = list(messages)
    if not out:
        return out
    t0 = out[0].timestamp_ns
    for fault in faults:
        lo = t0 + int(fault.start_s * 1e9)
        hi = lo + int(fault.duration_s * 1e9)
        inside = [k for k, m in enumerate(out)
                  if m.topic == fault.topic and lo <= m.timestamp_ns < hi]
        if not inside:
            raise FaultSpecError(f'fault {fault.kind} on {fault.topic} at {fault.start_s} s '
                                 'matches no message')
        if fault.kind == 'drop':
            drop = set(inside)
            out = [m for k, m in enumerate(out) if k not in drop]
        elif fault.kind == 'delay':
            for k in inside:
                out[k] = out[k]._replace(timestamp_ns=hi)
        elif fault.kind == 'duplicate':
            out += [out[k]._replace(timestamp_ns=out[k].timestamp_ns + 1) for k in inside]
        elif fault.kind == 'reorder':
            for a, b in zip(inside[0::2], inside[1::2]):
                out[a], out[b] = (out[b]._replace(timestamp_ns=out[a].timestamp_ns),
                                  out[a]._replace(timestamp_ns=out[b].timestamp_ns))
        elif fault.kind == 'freeze':
            first = out[inside[0]]
            for k in inside[1:]:
                out[k] = first._replace(timestamp_ns=out[k].timestamp_ns)
        elif fault.kind == 'nan':
            for k in inside:
                out[k] = _corrupt(out[k])
        out.sort(key=lambda m: m.timestamp_ns)
    return out
