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

"""QoS profiles, each chosen on purpose and written out policy by policy."""

from __future__ import annotations

from rclpy.duration import Duration
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy


def sensor_qos(depth: int, reliable: bool = False) -> QoSProfile:
    """
    Mocap poses and joint states: best effort, volatile, keep last.

    A late sample is worth less than the next one; a best-effort subscriber matches reliable and
    best-effort publishers. reliable=True is for lossless replays (CI), where every recorded sample
    must be judged.
    """
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=depth,
                      reliability=(ReliabilityPolicy.RELIABLE if reliable
                                   else ReliabilityPolicy.BEST_EFFORT),
                      durability=DurabilityPolicy.VOLATILE)


DEFAULT_STOP_RATE_HZ = 20.0
"""The monitor's default republish rate of the stop flag (parameter stop_publish_rate_hz)."""


def stop_deadline_s(rate_hz: float = DEFAULT_STOP_RATE_HZ) -> float:
    """Return the deadline the stop topic offers: twice its republish period (s)."""
    return 2.0 / rate_hz


def stop_qos(deadline_s: float = stop_deadline_s()) -> QoSProfile:
    """
    Return the stop flag's QoS: reliable and latched, with a DDS deadline.

    Reliable and latched (a controller that starts late gets the state at once), with a DDS
    deadline. The monitor offers twice its republish period; a subscriber that requests a
    deadline at least that long is told (a deadline-missed event) when the monitor falls
    silent, and must then treat the flag as a stop: a dead monitor's last transient-local False
    is otherwise indistinguishable from a healthy one's. A subscriber requesting a shorter
    deadline than offered is incompatible and receives nothing.
    """
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                      reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.TRANSIENT_LOCAL,
                      deadline=Duration(seconds=deadline_s))


STOP_QOS = stop_qos()
"""The stop flag at the default rate (deadline 0.1 s), for publisher and subscribers alike."""

STATUS_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=50,
                        reliability=ReliabilityPolicy.RELIABLE,
                        durability=DurabilityPolicy.VOLATILE)
"""One status per processed pose: reliable so that loggers and tests see every one."""

SPEED_SCALE_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10,
                             reliability=ReliabilityPolicy.RELIABLE,
                             durability=DurabilityPolicy.VOLATILE)
"""/singularity/speed_scale, one per status: reliable, so a controller never misses a slow-down;
volatile, since an old scale is worth nothing to a controller that starts late (it reads 0 from
the latched stop until the first status)."""

DIAGNOSTICS_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10,
                             reliability=ReliabilityPolicy.RELIABLE,
                             durability=DurabilityPolicy.VOLATILE)
"""/diagnostics as diagnostic_updater publishes it."""

REPLAY_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=100,
                        reliability=ReliabilityPolicy.RELIABLE,
                        durability=DurabilityPolicy.VOLATILE)
"""Replayed topics: reliable publishers match every subscriber, best effort or reliable."""

RCLCPP_DEFAULT_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                                reliability=ReliabilityPolicy.RELIABLE,
                                durability=DurabilityPolicy.VOLATILE)
"""The builders' topics (pr4dof profile): rclcpp's default QoS at depth 1, as their nodes create
every publisher and subscription; matches them both ways and keeps only the newest sample."""


def with_deadline(profile: QoSProfile, deadline_s: float) -> QoSProfile:
    """
    Return the same profile offering a DDS deadline (s).

    Subscribers that request none still match; those that request one at least this long are
    told when the publisher falls silent.
    """
    return QoSProfile(history=profile.history, depth=profile.depth,
                      reliability=profile.reliability, durability=profile.durability,
                      deadline=Duration(seconds=deadline_s))
