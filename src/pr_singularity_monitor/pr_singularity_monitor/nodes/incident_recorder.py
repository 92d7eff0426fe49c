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
The incident recorder node: keeps the last seconds and writes them to a bag on every stop.

It keeps the last seconds of the monitor's inputs and outputs and, on every stop (a rising
edge of /singularity/stop after it was clear), writes them to an MCAP bag in incident_dir.
Pure logic in incidents/recorder.py.
"""

from __future__ import annotations

import pathlib
import typing

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from pr_singularity_monitor_msgs.msg import SingularityStatus
from rclpy.event_handler import SubscriptionEventCallbacks
from rclpy.node import Node
from rclpy.serialization import deserialize_message
from std_msgs.msg import Bool

from .monitor import DIAGNOSTIC_SUFFIX, DIAGNOSTICS_TOPIC as MONITOR_DIAGNOSTICS, in_namespace
from .parameters import declare_all, ParameterSpec
from .qos import DEFAULT_STOP_RATE_HZ, DIAGNOSTICS_QOS, sensor_qos, stop_deadline_s, stop_qos
from .replay import message_class
from .runner import run_node
from ..bagio import BagError
from ..errors import ConfigError
from ..incidents import recorder
from ..monitoring import persist
from ..monitoring.decision import Reason, reason_text

NODE_NAME = 'incident_recorder'
STOP_TOPIC = 'singularity/stop'         # relative: a namespace moves the recorder with its monitor
STATUS_TOPIC = 'singularity/status'
DIAGNOSTICS_TOPIC = MONITOR_DIAGNOSTICS   # absolute: /diagnostics in every namespace
STATUS_TYPES = ('pr_singularity_monitor_msgs/msg/SingularityStatus',
                'pr_msgs/msg/SingularityStatus')
"""Our status's type name, and the one it had before it left pr_msgs (older recordings)."""
DEFAULT_RECORD = [
    'mocap/platform/pose=geometry_msgs/msg/PoseStamped',
    'joint_states=sensor_msgs/msg/JointState',
    'singularity/status=pr_singularity_monitor_msgs/msg/SingularityStatus',
    'singularity/stop=std_msgs/msg/Bool',
    'singularity/speed_scale=std_msgs/msg/Float64',
    '/diagnostics=diagnostic_msgs/msg/DiagnosticArray',
]

PARAMETERS = (
    ParameterSpec('incident_dir', '',
                  'where incident bags go; empty = $ROS_HOME/pr_singularity_monitor/incidents'),
    ParameterSpec('incident_pre_s', 5.0, 'seconds kept before the stop (s)', 0.0, 600.0),
    ParameterSpec('incident_post_s', 2.0, 'seconds kept after the stop (s)', 0.0, 600.0),
    ParameterSpec('incident_max_mb', 500.0,
                  "disk bound of this recorder's own incidents (MB, blocks allocated); its "
                  'oldest are removed first (the newest is always kept; folders it did not '
                  'write are never removed)', 0.1, 1e6),
    ParameterSpec('record', DEFAULT_RECORD,
                  'topics recorded, as TOPIC=package/msg/Type; singularity/stop must be one'),
    ParameterSpec('stop_publish_rate_hz', DEFAULT_STOP_RATE_HZ,
                  "the monitor's stop_publish_rate_hz: the stop subscription requests its "
                  'deadline (twice the period) and notes when it is missed', 0.1, 1000.0),
    ParameterSpec('diagnostics_period_s', 1.0,
                  "period of the recorder's /diagnostics (incidents written, lost) (s)",
                  0.01, 60.0),
)

RELIABLE = sensor_qos(200, reliable=True)
"""The monitor's own outputs (reliable publishers): nothing of an incident may be lost."""
BEST_EFFORT = sensor_qos(200)
"""Sensor inputs: best effort matches best-effort and reliable publishers alike."""


def parse_record(items: typing.Sequence[str]) -> list[tuple[str, str]]:
    out = []
    for item in items:
        topic, sep, msgtype = item.partition('=')
        if not sep or not topic.strip('/') or msgtype.count('/') != 2:
            raise ConfigError(f'record entry {item!r} is not TOPIC=package/msg/Type')
        out.append((topic, msgtype))
    if STOP_TOPIC not in {t.lstrip('/') for t, _ in out}:
        raise ConfigError(f'record must include {STOP_TOPIC}')
    return out


def incident_reason(samples: typing.Iterable[recorder.Sample], stop_ns: int,
                    status_topic: str = '/' + STATUS_TOPIC,
                    diagnostics_topic: str = DIAGNOSTICS_TOPIC, namespace: str = '/',
                    stop_topic: str = '/' + STOP_TOPIC, monitor_gone: bool = False) -> str:
    """
    Why the monitor stopped: the latched reasons of its first stopped status at or after the stop.

    Else (a stale-input stop: the monitor publishes no status while its inputs are silent) those
    of its first /diagnostics after the stop that report it stopped. Else SHUTDOWN when the
    stop was the monitor's last word: no stop flag after it and monitor_gone (the stop topic
    fell silent, has no publisher, or the recorder itself is shutting down). Else UNKNOWN.
    Topics as the samples hold them (resolved names).
    """
    from_diagnostics = ''
    flag_after = False
    for s in samples:
        if s.topic == stop_topic and s.t_ns > stop_ns:
            flag_after = True
        if s.t_ns < stop_ns - 50_000_000:
            continue
        if s.topic == status_topic and s.msgtype in STATUS_TYPES:
            status = deserialize_message(s.cdr, SingularityStatus)
            if status.stop and status.latched_reason:
                return reason_text(Reason(status.latched_reason))
        elif s.topic == diagnostics_topic and not from_diagnostics and \
                s.msgtype == 'diagnostic_msgs/msg/DiagnosticArray':
            from_diagnostics = _diagnostics_reason(deserialize_message(s.cdr, DiagnosticArray),
                                                   namespace)
    if from_diagnostics:
        return from_diagnostics
    return 'SHUTDOWN' if monitor_gone and not flag_after else 'UNKNOWN'


def _diagnostics_reason(array: DiagnosticArray, namespace: str) -> str:
    for status in array.status:
        if status.name.endswith(DIAGNOSTIC_SUFFIX) and in_namespace(status.name, namespace):
            values = {kv.key: kv.value for kv in status.values}
            reason = values.get('latched_reason', '')
            if values.get('stop') == 'True' and reason not in ('', 'NONE'):
                return reason
    return ''


class IncidentRecorderNode(Node):
    def __init__(self, **kwargs: typing.Any) -> None:
        super().__init__(NODE_NAME, **kwargs)
        p = declare_all(self, PARAMETERS)
        self.root = (pathlib.Path(p['incident_dir']) if p['incident_dir']
                     else persist.state_dir() / 'incidents')
        self.max_bytes = int(p['incident_max_mb'] * 1e6)
        self.recorder = recorder.Recorder(p['incident_pre_s'], p['incident_post_s'])
        self.written: list[pathlib.Path] = []
        self.lost: list[str] = []               # incidents that could not be written
        self.pruned_for_space = 0
        self.stop_silent = False
        self.stop_deadline_missed = 0
        self.ledger = recorder.Ledger(self.root)
        self.foreign_seen: set[str] = set()
        if self.ledger.problem:
            self.get_logger().error(self.ledger.problem)
        topics = parse_record(p['record'])
        for topic, msgtype in topics:
            try:
                cls = message_class(msgtype)
            except BagError as err:
                raise ConfigError(str(err)) from err
            kwargs = {}
            own = topic.lstrip('/')
            if own == STOP_TOPIC:
                qos = stop_qos(stop_deadline_s(p['stop_publish_rate_hz']))
                qos.depth = RELIABLE.depth
                kwargs['event_callbacks'] = SubscriptionEventCallbacks(
                    deadline=self.on_stop_deadline, incompatible_qos=self.on_stop_incompatible)
            elif own.startswith('singularity/') or own == DIAGNOSTICS_TOPIC.lstrip('/'):
                qos = RELIABLE
            else:
                qos = BEST_EFFORT
            # The bag holds the resolved name (/robot1/singularity/stop under a namespace).
            self.create_subscription(cls, topic, self._on_raw(self.resolve_topic_name(topic),
                                                              msgtype), qos, raw=True, **kwargs)
        # The stop and status entries as written (relative, or an absolute legacy name).
        resolved = {t.lstrip('/'): self.resolve_topic_name(t) for t, _ in topics}
        self.stop_topic = resolved[STOP_TOPIC]
        self.status_topic = resolved.get(STATUS_TOPIC, self.resolve_topic_name(STATUS_TOPIC))
        self.diagnostics_topic = resolved.get(DIAGNOSTICS_TOPIC.lstrip('/'),
                                              self.resolve_topic_name(DIAGNOSTICS_TOPIC))
        self.diag_pub = self.create_publisher(DiagnosticArray, DIAGNOSTICS_TOPIC,
                                              DIAGNOSTICS_QOS)
        self.create_timer(0.05, self.on_timer)
        self.create_timer(p['diagnostics_period_s'], self.publish_diagnostics)
        self.get_logger().info(f'recording {len(topics)} topics; '
                               f"incidents ({p['incident_pre_s']} s "
                               f"before to {p['incident_post_s']} s after each stop) go to "
                               f"{self.root}, at most {p['incident_max_mb']} MB")

    def _now_ns(self) -> int:
        return self.get_clock().now().nanoseconds

    def _on_raw(self, topic: str, msgtype: str) -> typing.Callable[[bytes], None]:
        def callback(raw: bytes) -> None:
            now = self._now_ns()
            self.recorder.add(recorder.Sample(now, topic, msgtype, bytes(raw)))
            if topic == self.stop_topic:
                if self.stop_silent:
                    self.stop_silent = False
                    self.get_logger().info('the stop topic is back')
                stopped = deserialize_message(raw, Bool).data
                if self.recorder.on_stop(stopped, now) is not None:
                    self.get_logger().warning('stop: recording an incident')
        return callback

    def on_stop_deadline(self, event: typing.Any) -> None:
        """Note that the monitor missed the stop topic's deadline (log, /diagnostics)."""
        self.stop_deadline_missed += int(getattr(event, 'total_count_change', 1) or 1)
        if not self.stop_silent:
            self.stop_silent = True
            self.get_logger().warning('the stop topic missed its deadline: the monitor is silent '
                                      'or gone; a stop it raised now may never reach this '
                                      'recorder')

    def on_stop_incompatible(self, event: typing.Any) -> None:
        self.stop_silent = True
        self.get_logger().error(
            f'a stop publisher has incompatible QoS (policy {event.last_policy_kind}): check '
            "that stop_publish_rate_hz matches the monitor's; no stop can be recorded")

    def on_timer(self, flush: bool = False) -> None:
        for incident in self.recorder.due(self._now_ns(), flush=flush):
            self._write(incident, shutting_down=flush)

    def _write(self, incident: recorder.Incident, shutting_down: bool = False) -> None:
        samples = self.recorder.window(incident)
        gone = shutting_down or self.stop_silent or self.count_publishers(self.stop_topic) == 0
        reason = incident_reason(self.recorder.buffer, incident.stop_ns, self.status_topic,
                                 self.diagnostics_topic, self.get_namespace(), self.stop_topic,
                                 monitor_gone=gone)
        folder = self.root / recorder.incident_name(incident.stop_ns, reason)
        custom = {'stop_time_ns': str(incident.stop_ns), 'reason': reason,
                  'window': f'{self.recorder.pre_ns / 1e9} s before to '
                            f'{self.recorder.post_ns / 1e9} s after the stop'}
        for attempt in (1, 2):
            try:
                self.root.mkdir(parents=True, exist_ok=True)
                recorder.write_incident(folder, samples, custom)
                break
            except (BagError, OSError) as err:
                if attempt == 1 and recorder.is_disk_full(err):
                    removed = recorder.make_room(self.root, recorder.estimated_size(samples),
                                                 self.get_logger().warning,
                                                 ledger=self.ledger, keep=folder.name)
                    self.pruned_for_space += len(removed)
                    if removed:
                        continue                 # retry once, with room made
                self.lost.append(folder.name)
                self.get_logger().error(f'incident LOST, not written: {err}')
                self.publish_diagnostics()
                return
        try:
            self.ledger.add(folder)              # the recorder's own record decides pruning
        except OSError as err:                   # (kept in memory for this run)
            self.get_logger().error(f'the incident ledger could not be saved: {err}')
        self.written.append(folder)
        self.lost.clear()                        # the newest incident is on disk again
        self.get_logger().info(f'incident written: {folder} ({len(samples)} messages)')
        recorder.enforce_limit(self.root, self.max_bytes, self.get_logger().warning,
                               self.ledger, keep=folder.name)
        self.publish_diagnostics()

    def foreign(self) -> list[str]:
        """Folders named incident_* that this recorder did not write (logged once each)."""
        names = recorder.foreign_folders(self.root, self.ledger)
        for name in names:
            if name not in self.foreign_seen:
                self.foreign_seen.add(name)
                self.get_logger().warning(
                    f'{self.root / name} was not written by this recorder (not in its '
                    'ledger): ignored, never removed nor counted against incident_max_mb')
        return names

    def publish_diagnostics(self) -> None:
        """incident_recorder: OK, WARN (the stop topic is silent), ERROR (an incident lost)."""
        status = DiagnosticStatus(name=f'{self.get_fully_qualified_name()}: incidents',
                                  hardware_id='3UPS+RPU')
        foreign = self.foreign()
        if self.lost:
            status.level = DiagnosticStatus.ERROR
            status.message = (f'{len(self.lost)} incident(s) LOST (not written; disk full or '
                              f'not writable): newest {self.lost[-1]}')
        elif self.stop_silent:
            status.level = DiagnosticStatus.WARN
            status.message = 'the stop topic is silent (deadline missed): stops may go unrecorded'
        elif foreign or self.ledger.problem:
            status.level = DiagnosticStatus.WARN
            status.message = (self.ledger.problem or
                              f'{len(foreign)} folder(s) in incident_dir not written by this '
                              f'recorder (ignored, never removed): {foreign[-1][:120]}')
        else:
            status.level, status.message = DiagnosticStatus.OK, 'recording'
        values = {'incidents_written_total': str(len(self.written)),
                  'foreign_folders': str(len(foreign)),
                  'incidents_lost': str(len(self.lost)),
                  'pruned_for_space_total': str(self.pruned_for_space),
                  'stop_topic_silent': str(self.stop_silent),
                  'stop_deadline_missed_total': str(self.stop_deadline_missed),
                  'incident_dir': str(self.root)}
        status.values = [KeyValue(key=k, value=v) for k, v in values.items()]
        array = DiagnosticArray(status=[status])
        array.header.stamp = self.get_clock().now().to_msg()
        self.diag_pub.publish(array)


def main(args: list[str] | None = None) -> int:
    """
    `ros2 run pr_singularity_monitor incident_recorder`; exit 1 on bad configuration.

    Incidents still pending at the end are written (what was recorded is not lost).
    """
    return run_node(NODE_NAME, IncidentRecorderNode, args,
                    before_destroy=lambda node: node.on_timer(flush=True))
