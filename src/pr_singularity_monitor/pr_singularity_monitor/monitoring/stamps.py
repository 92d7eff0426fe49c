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

"""Time-stamp checks: frozen, backwards, future and mismatched input stamps. Pure logic."""

from __future__ import annotations

import bisect
import collections
import dataclasses
import math
import typing


@dataclasses.dataclass(frozen=True)
class StampPolicy:
    max_future_s: float = 0.1    # a stamp later than now + this is rejected
    max_skew_s: float = 0.05     # pose and joint-state stamps may differ at most this much
    max_age_s: float = 0.1       # a sample older than this (node clock - stamp) is stale; 0 = off


class StampTracker:
    """Remembers the last accepted stamp of one stream and judges the next one."""

    def __init__(self, name: str) -> None:
        self.name = name
        self.last: float | None = None

    def check(self, stamp_s: float, now_s: float, policy: StampPolicy) -> str:
        """'' when the stamp is acceptable (and then remembered), else why it is not."""
        if not math.isfinite(stamp_s) or stamp_s <= 0.0:
            return f'{self.name} has no time stamp'
        if self.last is not None and stamp_s == self.last:
            return f'{self.name} stamp repeated ({stamp_s:.6f} s): frozen input'
        if self.last is not None and stamp_s < self.last:
            # Rejected, but the stream is re-based on it: a restarted publisher whose clock
            # starts earlier is accepted again from its next sample on (the stop stays latched).
            back = self.last - stamp_s
            self.last = stamp_s
            return f'{self.name} stamp went backwards by {back:.6f} s'
        if stamp_s > now_s + policy.max_future_s:
            return f'{self.name} stamp {stamp_s - now_s:.3f} s in the future'
        self.last = stamp_s
        return ''


def skew_problem(pose_s: float, joint_s: float | None, policy: StampPolicy) -> str:
    """'' when the pose and the joint state it is paired with are close enough in time."""
    if joint_s is None:
        return ''
    skew = abs(pose_s - joint_s)
    if skew > policy.max_skew_s:
        return (f'pose and joint-state stamps {skew:.3f} s apart '
                f'(limit {policy.max_skew_s} s)')
    return ''


class JointHistory:
    """
    The last accepted joint states, to pair each pose with the one nearest to it in time.

    Stamps strictly increasing, as StampTracker enforces; each pose is paired with the joint
    state nearest to it in time, whatever order the executor delivered the two streams in. 512
    entries hold 0.25 s of a 2 kHz stream.
    """

    def __init__(self, size: int = 512) -> None:
        self._stamps: collections.deque[float] = collections.deque(maxlen=size)
        self._values: collections.deque[typing.Any] = collections.deque(maxlen=size)

    def clear(self) -> None:
        self._stamps.clear()
        self._values.clear()

    def newest(self) -> tuple[float, typing.Any] | None:
        return (self._stamps[-1], self._values[-1]) if self._stamps else None

    def add(self, stamp_s: float, value: typing.Any) -> None:
        self._stamps.append(stamp_s)
        self._values.append(value)

    def nearest(self, stamp_s: float) -> tuple[float, typing.Any] | None:
        """(stamp, value) closest to stamp_s, None when empty."""
        if not self._stamps:
            return None
        if stamp_s >= self._stamps[-1]:
            return self._stamps[-1], self._values[-1]
        k = bisect.bisect_left(self._stamps, stamp_s)
        candidates = [i for i in (k - 1, k) if 0 <= i < len(self._stamps)]
        best = min(candidates, key=lambda i: abs(self._stamps[i] - stamp_s))
        return self._stamps[best], self._values[best]
