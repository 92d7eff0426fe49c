"""Time-stamp checks: frozen, backwards, future and mismatched input stamps. Pure logic."""

from __future__ import annotations

import collections
import dataclasses
import math
import typing


@dataclasses.dataclass(frozen=True)
class StampPolicy:
    max_future_s: float = 0.1    # a stamp later than now + this is rejected
    max_skew_s: float = 0.05     # pose and joint-state stamps may differ at most this much


class StampTracker:
    """Remembers the last accepted stamp of one stream and judges the next one."""

    def __init__(self, name: str) -> None:
        self.name = name
        self.last: float | None = None

    def check(self, stamp_s: float, now_s: float, policy: StampPolicy) -> str:
        """'' when the stamp is acceptable (and then remembered), else why it is not."""
        if not math.isfinite(stamp_s) or stamp_s <= 0.0:
            return f"{self.name} has no time stamp"
        if self.last is not None and stamp_s == self.last:
            return f"{self.name} stamp repeated ({stamp_s:.6f} s): frozen input"
        if self.last is not None and stamp_s < self.last:
            return f"{self.name} stamp went backwards by {self.last - stamp_s:.6f} s"
        if stamp_s > now_s + policy.max_future_s:
            return f"{self.name} stamp {stamp_s - now_s:.3f} s in the future"
        self.last = stamp_s
        return ""


def skew_problem(pose_s: float, joint_s: float | None, policy: StampPolicy) -> str:
    """'' when the pose and the joint state it is paired with are close enough in time."""
    if joint_s is None:
        return ""
    skew = abs(pose_s - joint_s)
    if skew > policy.max_skew_s:
        return (f"pose and joint-state stamps {skew:.3f} s apart "
                f"(limit {policy.max_skew_s} s)")
    return ""


class JointHistory:
    """The last few accepted joint states, so that each pose is paired with the one nearest to
    it in time whatever order the executor delivered the two streams in."""

    def __init__(self, size: int = 64) -> None:
        self._items: collections.deque[tuple[float, typing.Any]] = collections.deque(maxlen=size)

    def add(self, stamp_s: float, value: typing.Any) -> None:
        self._items.append((stamp_s, value))

    def nearest(self, stamp_s: float) -> tuple[float, typing.Any] | None:
        """(stamp, value) closest to stamp_s, None when empty."""
        if not self._items:
            return None
        return min(self._items, key=lambda item: abs(item[0] - stamp_s))
