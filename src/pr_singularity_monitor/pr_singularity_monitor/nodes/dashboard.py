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
The dashboard node: the operator's page over the monitor's topics.

Subscribes to the monitor's status, stop and /diagnostics, serves the operator's page on
127.0.0.1:8080 (dashboard/), and relays a reset only with the token.
"""

from __future__ import annotations

import ipaddress
import os
import pathlib
import stat
import threading
import time
import typing

from diagnostic_msgs.msg import DiagnosticArray
from pr_singularity_monitor_msgs.msg import SingularityStatus
from rclpy.event_handler import SubscriptionEventCallbacks
from rclpy.executors import MultiThreadedExecutor
from rclpy.node import Node
from std_msgs.msg import Bool
from std_srvs.srv import Trigger

from .monitor import (DIAGNOSTIC_SUFFIX, DIAGNOSTICS_TOPIC, in_namespace, RESET_SERVICE,
                      STATUS_TOPIC, STOP_TOPIC)
from .parameters import declare_all, ParameterSpec
from .qos import DEFAULT_STOP_RATE_HZ, DIAGNOSTICS_QOS, STATUS_QOS, stop_deadline_s, stop_qos
from .runner import run_node
from ..dashboard import auth, server
from ..dashboard.state import DashboardState, status_fields
from ..errors import ConfigError
from ..incidents import recorder
from ..monitoring import persist

NODE_NAME = 'singularity_dashboard'
RESET_TIMEOUT_S = 5.0
RECORDER_DIAGNOSTICS = 'incident_recorder'
DIAGNOSTIC_LEVELS = {0: 'OK', 1: 'WARN', 2: 'ERROR', 3: 'STALE'}
PUBLISHERS_CHECK_S = 0.1
IDENTITY_HOLD_S = 60.0
"""A status or stop publisher that changed (another node or writer) is marked this long."""
SOURCES_EVERY = 5
"""The sources are looked up every this many publisher checks (0.5 s)."""
SOURCE_WINDOW_S = 10.0
"""A diagnostics line seen under two names within this long is marked (two sources)."""

PARAMETERS = (
    ParameterSpec('host', '127.0.0.1',
                  'IP address to serve on; 127.0.0.1 = this computer only; any other address '
                  'exposes the page (a WARN at start; put TLS and a reverse proxy in front)'),
    ParameterSpec('allowed_hosts', '',
                  'comma-separated extra names accepted in the Host header (e.g. the reverse '
                  "proxy's); loopback names and the bound address always are"),
    ParameterSpec('port', 8080, 'TCP port (0 = any free port, logged)', 0, 65535),
    ParameterSpec('allow_reset', False,
                  "let the page's reset button call /singularity/reset (with the token)"),
    ParameterSpec('token_file', '',
                  'reset token file, created at first start (random, mode 0600); empty = '
                  '$ROS_HOME/pr_singularity_monitor/dashboard_token'),
    ParameterSpec('stale_after_s', 0.5,
                  'show NO DATA when no status came for this long, or the newest is stamped '
                  'longer ago on the node clock (s)', 0.01, 60.0),
    ParameterSpec('stop_publish_rate_hz', DEFAULT_STOP_RATE_HZ,
                  "the monitor's stop_publish_rate_hz: the stop subscription requests its "
                  'deadline (twice the period) and shows NO DATA when it is missed', 0.1, 1000.0),
    ParameterSpec('incident_dir', '',
                  'incident bags to list; empty = $ROS_HOME/pr_singularity_monitor/incidents'),
)


class DashboardNode(Node):
    def __init__(self, **kwargs: typing.Any) -> None:
        super().__init__(NODE_NAME, **kwargs)
        p = declare_all(self, PARAMETERS)
        try:
            host = server.parse_host(p['host'])
        except ValueError as err:
            raise ConfigError(f'host: {err}') from err
        self.state = DashboardState(stale_after_s=p['stale_after_s'],
                                    node_clock=lambda: self.get_clock().now().nanoseconds * 1e-9)
        token_path = (pathlib.Path(p['token_file']) if p['token_file']
                      else persist.state_dir() / 'dashboard_token')
        try:
            token = auth.load_or_create(token_path)
        except (OSError, ValueError) as err:
            raise ConfigError(f'token_file: {err}') from err
        self.incident_root = (pathlib.Path(p['incident_dir']) if p['incident_dir']
                              else persist.state_dir() / 'incidents')
        self.stop_silent = False
        self.last_seq: dict[str, int] = {}
        self.publishers_problem = ''
        self.checks = 0
        self.writers: dict[str, tuple[str, bytes]] = {}       # topic -> (node, gid) when one
        self.changed: dict[str, tuple[float, str]] = {}       # topic -> (when, what changed)
        self.diag_names: dict[str, dict[str, float]] = {
            'monitor diagnostics': {}, 'incident recorder': {}}   # name -> last seen
        self.create_subscription(SingularityStatus, STATUS_TOPIC, self.on_status, STATUS_QOS)
        self.create_subscription(
            Bool, STOP_TOPIC, self.on_stop, stop_qos(stop_deadline_s(p['stop_publish_rate_hz'])),
            event_callbacks=SubscriptionEventCallbacks(
                deadline=self.on_stop_deadline, incompatible_qos=self.on_stop_incompatible))
        self.create_subscription(DiagnosticArray, DIAGNOSTICS_TOPIC, self.on_diagnostics,
                                 DIAGNOSTICS_QOS)
        self.create_timer(PUBLISHERS_CHECK_S, self.check_publishers)
        self.reset_client = self.create_client(Trigger, RESET_SERVICE)
        backend = server.Backend(self.state, self.call_reset, p['allow_reset'], token,
                                 lambda: recorder.listing(self.incident_root), self.incident_path,
                                 self.get_logger().info)
        allowed = [h for h in p['allowed_hosts'].split(',') if h.strip()]
        try:
            self.http = server.make_server(host, p['port'], backend, allowed)
        except OSError as err:
            raise ConfigError(f"cannot serve on {p['host']}:{p['port']}: {err}") from err
        self.port = self.http.server_address[1]
        server.serve_in_thread(self.http)
        url = f'http://{server.host_name(host)}:{self.port}/'
        reset = (f'allowed with the token in {token_path}' if p['allow_reset']
                 else 'disabled')
        self.get_logger().info(f'dashboard on {url} (reset {reset})')
        if not server.is_loopback(host):
            who = ('every network this computer is on' if ipaddress.ip_address(host).is_unspecified
                   else f'every computer that can reach {host}')
            self.get_logger().warning(
                f'the dashboard is bound to {host}, not to loopback: {who} can now open the page '
                f'on port {self.port}, unencrypted (and clear a stop with the token when '
                'allow_reset is on); put TLS and a reverse proxy in front (docs/dashboard.md)')

    def on_status(self, msg: SingularityStatus, info: typing.Any) -> None:
        self._check_sequence(STATUS_TOPIC, info)
        self.state.on_status(status_fields(msg))

    def _check_sequence(self, topic: str, info: typing.Any) -> None:
        """One writer's sequence numbers only rise: one that does not is a second writer."""
        seq = info.get('publication_sequence_number') if isinstance(info, dict) else None
        if not seq:
            return                           # not reported by this middleware
        last = self.last_seq.get(topic)
        self.last_seq[topic] = seq
        if last is not None and seq <= last:
            self.state.on_interleaved(f'two writers publish {topic} (their samples interleave):'
                                      ' one may be forged, the monitor cannot be told apart')

    def check_publishers(self) -> None:
        """NO DATA while the status or the stop flag has more than one publisher."""
        many = [f'{n} publishers of {topic}' for topic in (STATUS_TOPIC, STOP_TOPIC)
                if (n := self.count_publishers(topic)) > 1]
        why = (f"{', '.join(many)}: only the monitor may publish them and the ROS graph is "
               'unauthenticated (docs/fail-safety.md); the page cannot tell which is the '
               'monitor' if many else '')
        if why and not self.publishers_problem:
            self.get_logger().error(why)
        elif self.publishers_problem and not why:
            self.get_logger().info('one publisher of the status and the stop flag again')
        self.publishers_problem = why
        self.state.on_publishers(why)
        self.checks += 1
        if self.checks % SOURCES_EVERY == 1:     # (graph queries: not at 10 Hz)
            self.state.on_sources(self.sources())

    def sources(self) -> dict[str, dict[str, str]]:
        """
        Who says what, from the graph: each line's node, marked when it is not one or changed.

        The status and the stop flag: their publishers' nodes (marked when there are several
        or none, or for IDENTITY_HOLD_S after the one publisher changed: another node or
        another writer of the same name). The diagnostics lines: the name each status
        carries, marked when two names were seen within SOURCE_WINDOW_S, when no node or
        several nodes of that name are in the graph, or (the monitor's) when it is not the
        status publisher's node. The graph is unauthenticated: a forger that takes a dead
        node's name and place is not told apart (SROS2, docs/dashboard.md).
        """
        now = time.monotonic()
        out: dict[str, dict[str, str]] = {}
        for label, topic in (('status', STATUS_TOPIC), ('stop flag', STOP_TOPIC)):
            infos = self.get_publishers_info_by_topic(self.resolve_topic_name(topic))
            nodes = [_fq(i.node_namespace, i.node_name) for i in infos]
            marked = ''
            if len(infos) == 1:
                writer = (nodes[0], bytes(infos[0].endpoint_gid))
                before = self.writers.get(topic)
                if before is not None and before != writer:
                    what = (f'publisher changed: was {before[0]}, now {writer[0]}'
                            if before[0] != writer[0] else
                            f'publisher changed: a new writer under {writer[0]} (restarted?)')
                    self.changed[topic] = (now, what)
                    self.get_logger().warning(f'{topic}: {what}')
                self.writers[topic] = writer
                when, what = self.changed.get(topic, (-IDENTITY_HOLD_S, ''))
                if now - when < IDENTITY_HOLD_S:
                    marked = f'{what}, {now - when:.0f} s ago'
            elif infos:
                marked = f'{len(infos)} publishers: only the monitor may publish it'
            else:
                marked = 'no publisher'
            out[label] = {'from': ', '.join(nodes) or '-', 'marked': marked}
        graph = [_fq(ns, n) for n, ns in self.get_node_names_and_namespaces()]
        for label, seen in self.diag_names.items():
            for name in [n for n, t in seen.items() if now - t > SOURCE_WINDOW_S]:
                del seen[name]
            if not seen:
                continue
            names = sorted(seen, key=seen.get)
            node = names[-1].split(':', 1)[0]
            marks = []
            if len(names) > 1:
                marks.append(f'{len(names)} sources: {", ".join(names)}')
            count = graph.count(node)
            if count != 1:
                marks.append(f'{count} nodes named {node} in the graph')
            if label == 'monitor diagnostics' and node not in out['status']['from'].split(', '):
                marks.append('not the status publisher')
            out[label] = {'from': names[-1], 'marked': '; '.join(marks)}
        return out

    def on_stop(self, msg: Bool, info: typing.Any) -> None:
        self._check_sequence(STOP_TOPIC, info)
        if self.stop_silent and self.state.stop_flag is not None:
            self.get_logger().info('the stop topic is back')
        self.stop_silent = False
        self.state.on_stop(msg.data)

    def on_stop_deadline(self, _event: typing.Any) -> None:
        """Show NO DATA until the monitor publishes again: it missed the stop topic's deadline."""
        self.state.on_stop_silent()
        if not self.stop_silent and self.state.stop_flag is not None:   # not before the first
            self.get_logger().warning('the stop topic missed its deadline (the monitor is silent '
                                      'or gone): NO DATA')
        self.stop_silent = True

    def on_stop_incompatible(self, event: typing.Any) -> None:
        self.state.on_stop_silent()
        self.get_logger().error(
            f'a stop publisher has incompatible QoS (policy {event.last_policy_kind}): check '
            "that stop_publish_rate_hz matches the monitor's; NO DATA until it does")

    def on_diagnostics(self, msg: DiagnosticArray) -> None:
        for status in msg.status:
            if not in_namespace(status.name, self.get_namespace()):
                continue                        # /diagnostics is absolute: another robot's
            if status.name.endswith(DIAGNOSTIC_SUFFIX):
                self.diag_names['monitor diagnostics'][status.name[:200]] = time.monotonic()
                self.state.on_diagnostics({kv.key: kv.value for kv in status.values})
            elif status.name.split(':', 1)[0].rsplit('/', 1)[-1] == RECORDER_DIAGNOSTICS:
                self.diag_names['incident recorder'][status.name[:200]] = time.monotonic()
                level = status.level
                level = level[0] if isinstance(level, (bytes, bytearray)) else int(level)
                self.state.on_recorder(DIAGNOSTIC_LEVELS.get(level, 'ERROR'), status.message)

    def incident_path(self, name: str) -> pathlib.Path | None:
        """Return incident name's folder: a real directory (no symlink) with a metadata file."""
        folder = self.incident_root / name
        try:
            if not name.startswith('incident_') or '/' in name or \
                    not stat.S_ISDIR(os.lstat(folder).st_mode) or \
                    not stat.S_ISREG(os.lstat(folder / 'metadata.yaml').st_mode):
                return None
        except OSError:
            return None
        return folder

    def call_reset(self) -> tuple[bool, str]:
        """From an HTTP thread: call the monitor's reset and wait for its answer."""
        if not self.reset_client.wait_for_service(timeout_sec=1.0):
            return False, "the monitor's reset service is not available"
        done = threading.Event()
        future = self.reset_client.call_async(Trigger.Request())
        future.add_done_callback(lambda _f: done.set())
        if not done.wait(RESET_TIMEOUT_S):
            future.cancel()
            return False, f'the monitor did not answer within {RESET_TIMEOUT_S} s'
        result = future.result()
        return bool(result.success), str(result.message)

    def destroy_node(self) -> None:
        self.http.stop()
        super().destroy_node()


def _fq(namespace: str, name: str) -> str:
    """Return a node's fully qualified name (/ns/name)."""
    return f"{namespace.rstrip('/')}/{name}"


def main(args: list[str] | None = None) -> int:
    """`ros2 run pr_singularity_monitor dashboard`; exit 1 on bad configuration."""
    return run_node(NODE_NAME, DashboardNode, args,
                    executor=lambda: MultiThreadedExecutor(num_threads=2))
