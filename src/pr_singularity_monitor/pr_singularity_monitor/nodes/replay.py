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
The replay node: streams a rosbag2 MCAP bag with its recorded timing.

`ros2 run pr_singularity_monitor replay --ros-args -p bag:=PATH [-p rate:=2.0] ...`
Exits 0 at the end of the bag (unless loop), 1 with a clear message for a bad bag or parameter.
"""

from __future__ import annotations

import importlib
import threading
import time
import typing

import rclpy
from rclpy.node import Node
from rclpy.serialization import deserialize_message
from rosgraph_msgs.msg import Clock as ClockMsg

from .parameters import declare_all, ParameterSpec
from .qos import REPLAY_QOS
from .runner import run_node
from ..bagio import Bag, BagError, read_bag
from ..errors import ConfigError
from ..faults.inject import apply_faults, FaultSpecError, parse_faults

NODE_NAME = 'bag_replay'
PARAMETERS = (
    ParameterSpec('bag', '', 'path of the rosbag2 bag folder (metadata.yaml + .mcap); required'),
    ParameterSpec('rate', 1.0, 'playback rate factor (2.0 = twice as fast)', 1e-3, 1000.0),
    ParameterSpec('start_offset_s', 0.0, "skip this much of the bag's start (s)", 0.0, 1e9),
    ParameterSpec('duration_s', 0.0,
                  'play only this much of the bag after the offset (s); 0 = all', 0.0, 1e9),
    ParameterSpec('loop', False, 'start over at the end instead of exiting'),
    ParameterSpec('topics', '', 'comma-separated topics to play; empty plays every topic'),
    ParameterSpec('remap', '', 'comma-separated FROM:=TO topic renames, e.g. /a:=/b'),
    ParameterSpec('publish_clock', False, "publish /clock with the bag's recording time"),
    ParameterSpec('restamp', False,
                  'shift every header.stamp to the present (now at start + recorded offset / '
                  'rate), so that a monitor judging sample age on the system clock accepts the '
                  'recording; stamp faults (freeze, reorder, delay) keep their effect'),
    ParameterSpec('wait_for_subscribers_s', 0.0,
                  'wait up to this long for a subscriber on every played topic before '
                  'starting (s)',
                  0.0, 600.0),
    ParameterSpec('progress_period_s', 5.0, 'log progress this often (s)', 0.1, 3600.0),
    ParameterSpec('faults', '',
                  "fault injection, ';'-separated KIND:TOPIC:START_S:DURATION_S "
                  '(drop, delay, duplicate, reorder, freeze, nan); empty = none'),
)


def parse_remap(text: str) -> dict[str, str]:
    """'/a:=/b,/c:=/d' -> {'/a': '/b', '/c': '/d'}; ConfigError for a malformed item."""
    out = {}
    for item in filter(None, (s.strip() for s in text.split(','))):
        src, sep, dst = item.partition(':=')
        if not sep or not src or not dst:
            raise ConfigError(f"remap item '{item}' is not FROM:=TO")
        out[src] = dst
    return out


def message_class(msgtype: str) -> typing.Any:
    """Return the rclpy message class of 'pkg/msg/Name'."""
    pkg, _, name = msgtype.split('/')
    try:
        return getattr(importlib.import_module(f'{pkg}.msg'), name)
    except (ImportError, AttributeError) as err:
        raise BagError(f'message type {msgtype} is not available in this environment') from err


class ReplayNode(Node):
    """Publishes the bag's messages at their recorded offsets, scaled by rate."""

    def __init__(self, **kwargs: typing.Any) -> None:
        super().__init__(NODE_NAME, **kwargs)
        p = declare_all(self, PARAMETERS)
        if not p['bag']:
            raise ConfigError("parameter 'bag' is required (-p bag:=PATH)")
        selected = [t.strip() for t in p['topics'].split(',') if t.strip()]
        remap = parse_remap(p['remap'])
        self.bag: Bag = read_bag(p['bag'], selected)
        if not self.bag.messages:
            raise BagError(f'bag {self.bag.path} holds no message on the selected topics')
        self.rate = p['rate']
        self.loop = p['loop']
        self.progress_period = p['progress_period_s']
        t0 = self.bag.messages[0].timestamp_ns + int(p['start_offset_s'] * 1e9)
        try:
            faults = parse_faults(p['faults'])
            messages = apply_faults(self.bag.messages, faults)
        except FaultSpecError as err:
            raise ConfigError(str(err)) from err
        for fault in faults:
            self.get_logger().warning(f'injecting fault {fault.kind} on {fault.topic} at '
                                      f'{fault.start_s} s for {fault.duration_s} s')
        t1 = t0 + int(p['duration_s'] * 1e9) if p['duration_s'] > 0 else None
        self.messages = [m for m in messages
                         if m.timestamp_ns >= t0 and (t1 is None or m.timestamp_ns < t1)]
        if not self.messages:
            raise BagError(f"start_offset_s {p['start_offset_s']} is past the end of the bag")
        self.t0 = self.messages[0].timestamp_ns
        self.publishers_by_topic = {}
        self.restamped: dict[str, typing.Any] = {}      # topic -> message class with a header
        self.restamp_base_ns: int | None = None
        for info in self.bag.topics:
            # A bag's names are absolute; played relative, so that -r __ns:=/robot1 moves them.
            out = remap.get(info.name, info.name.lstrip('/'))
            cls = message_class(info.msgtype)
            self.publishers_by_topic[info.name] = self.create_publisher(cls, out, REPLAY_QOS)
            out = self.publishers_by_topic[info.name].topic_name
            if (p['restamp']
                    and cls.get_fields_and_field_types().get('header') == 'std_msgs/Header'):
                self.restamped[info.name] = cls
            self.get_logger().info(f'playing {info.name} -> {out} [{info.msgtype}], '
                                   f'{info.count} messages')
        # /clock stays absolute: rclpy's time source of every node listens on /clock.
        self.clock_pub = (self.create_publisher(ClockMsg, '/clock', REPLAY_QOS)
                          if p['publish_clock'] else None)
        self.wait_s = p['wait_for_subscribers_s']
        self.played = 0
        self.done = False
        self.on_sent: typing.Callable[[typing.Any], None] | None = None

    def _subscribers_ready(self) -> bool:
        return all(pub.get_subscription_count() > 0 for pub in self.publishers_by_topic.values())

    def _publish(self, msg: typing.Any) -> None:
        if self.clock_pub is not None:          # the clock first: a sample is never ahead of it
            clock = ClockMsg()
            clock.clock.sec, clock.clock.nanosec = divmod(msg.timestamp_ns, 1_000_000_000)
            self.clock_pub.publish(clock)
        cls = self.restamped.get(msg.topic)
        if cls is None:
            self.publishers_by_topic[msg.topic].publish(msg.rawdata)
        else:
            self.publishers_by_topic[msg.topic].publish(self._restamp(msg.rawdata, cls))
        self.played += 1
        if self.on_sent is not None:
            self.on_sent(msg)

    def _restamp(self, raw: bytes, cls: typing.Any) -> typing.Any:
        """Return the message with header.stamp moved by the offset of this pass's start."""
        out = deserialize_message(raw, cls)
        stamp = out.header.stamp
        recorded = stamp.sec * 1_000_000_000 + stamp.nanosec
        if recorded > 0:                      # a missing stamp stays missing
            new = self.restamp_base_ns + int((recorded - self.t0) / self.rate)
            stamp.sec, stamp.nanosec = divmod(max(new, 1), 1_000_000_000)
        return out

    def play(self, stop: threading.Event | None = None) -> None:
        """
        Publish every message at its recorded offset (scaled by rate) on the steady clock.

        A plain sleep loop, not an executor timer: publishing needs no spinning, and a timer
        that wakes every few milliseconds would cost more than the messages themselves. Safe to
        run in its own thread while an executor spins the other nodes.
        """
        stop = stop or threading.Event()
        deadline = time.monotonic() + self.wait_s
        if self.wait_s > 0:
            while (not self._subscribers_ready() and time.monotonic() < deadline
                   and not stop.is_set()):
                time.sleep(0.01)
            # Matching is seen on the writer's side first; give the readers time to finish
            # discovery too, or the first best-effort samples can be lost.
            stop.wait(DISCOVERY_SETTLE_S)
        while not stop.is_set():
            # The base stamp is read before the steady start, so that a restamped message is
            # never stamped later than the moment it is published (a negative age).
            self.restamp_base_ns = self.get_clock().now().nanoseconds
            start = time.monotonic()
            last_progress = start
            for index, msg in enumerate(self.messages):
                due = start + (msg.timestamp_ns - self.t0) * 1e-9 / self.rate
                while (delay := due - time.monotonic()) > 0:      # never early
                    if stop.wait(delay):
                        return
                self._publish(msg)
                now = time.monotonic()
                if now - last_progress >= self.progress_period:
                    last_progress = now
                    self.get_logger().info(f'played {index + 1}/{len(self.messages)} messages '
                                           f'({100.0 * (index + 1) / len(self.messages):.0f}%)')
            if not self.loop:
                break
        self.done = True
        self.get_logger().info(f'end of bag: played {self.played} messages')


DISCOVERY_SETTLE_S = 0.3
"""Pause after the subscribers are matched, before the first message (s)."""

LINGER_S = 0.5
"""Time spent spinning after the last message so that it leaves the process before exit."""


def _play(node: ReplayNode, executor: typing.Any) -> None:
    stop = threading.Event()
    player = threading.Thread(target=node.play, args=(stop,), daemon=True)
    player.start()
    try:
        while rclpy.ok() and player.is_alive():
            executor.spin_once(timeout_sec=0.1)
    finally:
        stop.set()
        player.join()
    linger_end = time.monotonic() + LINGER_S
    while rclpy.ok() and time.monotonic() < linger_end:
        executor.spin_once(timeout_sec=0.05)


def main(args: list[str] | None = None) -> int:
    """
    Entry point of `ros2 run pr_singularity_monitor replay`.

    Exit 1 on a bad bag or configuration.
    """
    return run_node(NODE_NAME, ReplayNode, args, spin=_play, errors=(ConfigError, BagError))
