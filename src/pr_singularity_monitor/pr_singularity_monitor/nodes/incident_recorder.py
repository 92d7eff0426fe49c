"""The incident recorder node: keeps the last seconds of the monitor's inputs and outputs and,
on every stop (a rising edge of /singularity/stop after it was clear), writes them to an MCAP
bag in incident_dir. Pure logic in incidents/recorder.py."""

from __future__ import annotations

import pathlib
import typing

from rclpy.node import Node
from rclpy.serialization import deserialize_message
from std_msgs.msg import Bool

from pr_msgs.msg import SingularityStatus

from ..bagio import BagError
from ..errors import ConfigError
from ..incidents import recorder
from ..monitoring import persist
from ..monitoring.decision import Reason, reason_text
from .parameters import ParameterSpec, declare_all
from .qos import sensor_qos
from .replay import message_class
from .runner import run_node

NODE_NAME = "incident_recorder"
STOP_TOPIC = 'singularity/stop'         # relative: a namespace moves the recorder with its monitor
STATUS_TOPIC = 'singularity/status'
DEFAULT_RECORD = [
    'mocap/platform/pose=geometry_msgs/msg/PoseStamped',
    'joint_states=sensor_msgs/msg/JointState',
    'singularity/status=pr_msgs/msg/SingularityStatus',
    'singularity/stop=std_msgs/msg/Bool',
    'singularity/speed_scale=std_msgs/msg/Float64',
    'diagnostics=diagnostic_msgs/msg/DiagnosticArray',
]

PARAMETERS = (
    ParameterSpec("incident_dir", "",
                  "where incident bags go; empty = $ROS_HOME/pr_singularity_monitor/incidents"),
    ParameterSpec("incident_pre_s", 5.0, "seconds kept before the stop (s)", 0.0, 600.0),
    ParameterSpec("incident_post_s", 2.0, "seconds kept after the stop (s)", 0.0, 600.0),
    ParameterSpec("incident_max_mb", 500.0,
                  "disk bound of all incidents (MB); the oldest are removed first (the newest "
                  "is always kept)", 0.1, 1e6),
    ParameterSpec("record", DEFAULT_RECORD,
                  "topics recorded, as TOPIC=package/msg/Type; singularity/stop must be one"),
)

RELIABLE = sensor_qos(200, reliable=True)
"""The monitor's own outputs (reliable publishers): nothing of an incident may be lost."""
BEST_EFFORT = sensor_qos(200)
"""Sensor inputs: best effort matches best-effort and reliable publishers alike."""


def parse_record(items: typing.Sequence[str]) -> list[tuple[str, str]]:
    out = []
    for item in items:
        topic, sep, msgtype = item.partition("=")
        if not sep or not topic.strip('/') or msgtype.count("/") != 2:
            raise ConfigError(f"record entry {item!r} is not TOPIC=package/msg/Type")
        out.append((topic, msgtype))
    if STOP_TOPIC not in {t.lstrip('/') for t, _ in out}:
        raise ConfigError(f"record must include {STOP_TOPIC}")
    return out


class IncidentRecorderNode(Node):
    def __init__(self, **kwargs: typing.Any) -> None:
        super().__init__(NODE_NAME, **kwargs)
        p = declare_all(self, PARAMETERS)
        self.root = (pathlib.Path(p["incident_dir"]) if p["incident_dir"]
                     else persist.state_dir() / "incidents")
        self.max_bytes = int(p["incident_max_mb"] * 1e6)
        self.recorder = recorder.Recorder(p["incident_pre_s"], p["incident_post_s"])
        self.written: list[pathlib.Path] = []
        topics = parse_record(p["record"])
        for topic, msgtype in topics:
            try:
                cls = message_class(msgtype)
            except BagError as err:
                raise ConfigError(str(err)) from err
            own = topic.lstrip('/')
            qos = RELIABLE if own.startswith('singularity/') or own == 'diagnostics' \
                else BEST_EFFORT
            # The bag holds the resolved name (/robot1/singularity/stop under a namespace).
            self.create_subscription(cls, topic, self._on_raw(self.resolve_topic_name(topic),
                                                              msgtype), qos, raw=True)
        # The stop and status entries as written (relative, or an absolute legacy name).
        resolved = {t.lstrip('/'): self.resolve_topic_name(t) for t, _ in topics}
        self.stop_topic = resolved[STOP_TOPIC]
        self.status_topic = resolved.get(STATUS_TOPIC, self.resolve_topic_name(STATUS_TOPIC))
        self.create_timer(0.05, self.on_timer)
        self.get_logger().info(f"recording {len(topics)} topics; incidents ({p['incident_pre_s']} s "
                               f"before to {p['incident_post_s']} s after each stop) go to "
                               f"{self.root}, at most {p['incident_max_mb']} MB")

    def _now_ns(self) -> int:
        return self.get_clock().now().nanoseconds

    def _on_raw(self, topic: str, msgtype: str) -> typing.Callable[[bytes], None]:
        def callback(raw: bytes) -> None:
            now = self._now_ns()
            self.recorder.add(recorder.Sample(now, topic, msgtype, bytes(raw)))
            if topic == self.stop_topic:
                stopped = deserialize_message(raw, Bool).data
                if self.recorder.on_stop(stopped, now) is not None:
                    self.get_logger().warning("stop: recording an incident")
        return callback

    def on_timer(self, flush: bool = False) -> None:
        for incident in self.recorder.due(self._now_ns(), flush=flush):
            self._write(incident)

    def _reason(self, samples: typing.Sequence[recorder.Sample], stop_ns: int) -> str:
        """The latched reasons of the first stopped status at or after the stop."""
        for s in samples:
            if s.topic == self.status_topic and s.t_ns >= stop_ns - 50_000_000:
                status = deserialize_message(s.cdr, SingularityStatus)
                if status.stop and status.latched_reason:
                    return reason_text(Reason(status.latched_reason))
        return "UNKNOWN"

    def _write(self, incident: recorder.Incident) -> None:
        samples = self.recorder.window(incident)
        reason = self._reason(samples, incident.stop_ns)
        folder = self.root / recorder.incident_name(incident.stop_ns, reason)
        try:
            self.root.mkdir(parents=True, exist_ok=True)
            recorder.write_incident(folder, samples, {
                "stop_time_ns": str(incident.stop_ns), "reason": reason,
                "window": f"{self.recorder.pre_ns / 1e9} s before to "
                          f"{self.recorder.post_ns / 1e9} s after the stop"})
        except (BagError, OSError) as err:
            self.get_logger().error(f"incident not written: {err}")
            return
        self.written.append(folder)
        self.get_logger().info(f"incident written: {folder} ({len(samples)} messages)")
        recorder.enforce_limit(self.root, self.max_bytes, self.get_logger().warning)


def main(args: list[str] | None = None) -> int:
    """`ros2 run pr_singularity_monitor incident_recorder`; exit 1 on bad configuration.
    Incidents still pending at the end are written (what was recorded is not lost)."""
    return run_node(NODE_NAME, IncidentRecorderNode, args,
                    before_destroy=lambda node: node.on_timer(flush=True))
