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
Who says what on the page (issue 31 item 5), against a real ROS graph.

Found by an outside review: while the real recorder reported an incident LOST to a full disk, a
forged `incident_recorder: incidents` OK replaced it on the page. Now a LOST stays until the
operator acknowledges it (with the token), every line names the node it comes from, and a
source that changed or is not alone is marked.
"""

from __future__ import annotations

import json
import pathlib
import threading
import time
import urllib.error
import urllib.request

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from pr_singularity_monitor.nodes.dashboard import DashboardNode
from pr_singularity_monitor.nodes.qos import DIAGNOSTICS_QOS
import pytest
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rosutil import overrides

from test_dashboard import chromium_driver
from test_dashboard_graph import Forger

WAIT_S = 20.0
"""Bound on how long a change in the graph takes to reach the API on a saturated machine."""


def test_the_recorder_alarm_outlives_any_later_report_until_acknowledged() -> None:
    from pr_singularity_monitor.dashboard.state import DashboardState
    clock = [100.0]
    st = DashboardState(clock=lambda: clock[0], node_clock=lambda: clock[0])
    st.on_recorder('ERROR', '1 incident(s) LOST (disk full)')
    st.on_recorder('OK', 'recording')                           # forged or not: no matter
    clock[0] += 3600.0                                          # nor does time
    snap = st.snapshot()
    assert snap['recorder'] is None                             # the report itself is old
    assert snap['recorder_alarm'] == {'message': '1 incident(s) LOST (disk full)',
                                      'count': 1, 'latest': '1 incident(s) LOST (disk full)'}
    st.on_recorder('ERROR', '2 incident(s) LOST')
    assert st.snapshot()['recorder_alarm']['count'] == 2
    assert st.ack_recorder() and st.snapshot()['recorder_alarm'] is None
    assert not st.ack_recorder()
    st.on_sources({'status': {'from': 'x' * 1000, 'marked': '<b>'}})
    assert st.snapshot()['sources'] == {'status': {'from': 'x' * 400, 'marked': '<b>'}}


class Monitor(Forger):
    """Plays the monitor: statuses, the stop flag, and its own diagnostics line only."""

    def tick_diagnostics(self) -> None:
        line = DiagnosticStatus(name=f'{self.get_fully_qualified_name()}: Type II singularity',
                                values=[KeyValue(key='pose_rate_hz', value='100.0')])
        self.diag_pub.publish(DiagnosticArray(status=[line]))


class RecorderVoice(Node):
    """A node saying `<its name>: incidents` on /diagnostics with a level and message."""

    def __init__(self, context, name: str, level: int, message: str) -> None:
        super().__init__(name, context=context)
        self.pub = self.create_publisher(DiagnosticArray, '/diagnostics', DIAGNOSTICS_QOS)
        self.level, self.message = level, message
        self.create_timer(0.1, self.tick)

    def tick(self) -> None:
        line = DiagnosticStatus(name=f'{self.get_fully_qualified_name()}: incidents',
                                level=self.level, message=self.message)
        self.pub.publish(DiagnosticArray(status=[line]))


class Graph:
    def __init__(self, context, tmp_path: pathlib.Path) -> None:
        self.context = context
        self.dashboard = DashboardNode(context=context, parameter_overrides=overrides({
            'port': 0, 'token_file': str(tmp_path / 'token'),
            'incident_dir': str(tmp_path / 'incidents')}))
        self.token = (tmp_path / 'token').read_text().strip()
        self.url = f'http://127.0.0.1:{self.dashboard.port}'
        self.executor = SingleThreadedExecutor(context=context)
        self.executor.add_node(self.dashboard)
        self.nodes: list[Node] = []
        self.lock = threading.Lock()
        self.running = True
        self.thread = threading.Thread(target=self._spin, daemon=True)
        self.thread.start()

    def _spin(self) -> None:
        while self.running:
            with self.lock:
                self.executor.spin_once(timeout_sec=0.005)

    def add(self, node: Node) -> Node:
        with self.lock:
            self.executor.add_node(node)
            self.nodes.append(node)
        return node

    def remove(self, node: Node) -> None:
        with self.lock:
            self.executor.remove_node(node)
            self.nodes.remove(node)
            node.destroy_node()

    def get(self) -> dict:
        with urllib.request.urlopen(self.url + '/api/status', timeout=5) as r:
            return json.loads(r.read())

    def until(self, check, what: str) -> dict:
        end = time.monotonic() + WAIT_S
        while time.monotonic() < end:
            snap = self.get()
            if check(snap):
                return snap
            time.sleep(0.05)
        raise AssertionError(f'not within {WAIT_S} s: {what}; last: {snap}')

    def ack(self, token: str | None) -> int:
        req = urllib.request.Request(self.url + '/api/recorder/ack', method='POST', data=b'')
        if token is not None:
            req.add_header('Authorization', f'Bearer {token}')
        try:
            with urllib.request.urlopen(req, timeout=5) as r:
                return r.status
        except urllib.error.HTTPError as err:
            return err.code

    def close(self) -> None:
        self.running = False
        self.thread.join(timeout=5)
        self.executor.shutdown()
        for node in [*self.nodes, self.dashboard]:
            node.destroy_node()


@pytest.fixture()
def graph(ros_context, tmp_path):
    g = Graph(ros_context, tmp_path)
    yield g
    g.close()


def test_a_lost_incident_stays_until_acknowledged_whatever_says_ok(graph) -> None:
    from selenium.webdriver.common.by import By
    g = graph
    g.add(Monitor(g.context, name='singularity_monitor'))
    real = g.add(RecorderVoice(g.context, 'incident_recorder', DiagnosticStatus.ERROR,
                               '1 incident(s) LOST (not written; disk full)'))
    snap = g.until(lambda s: s['recorder_alarm'] is not None and
                   'incident recorder' in s['sources'], 'the LOST alarm and its source')
    assert 'LOST' in snap['recorder_alarm']['message']
    assert snap['sources']['incident recorder'] == {'from': '/incident_recorder: incidents',
                                                    'marked': ''}
    g.remove(real)                                   # the real recorder is silent or dead ...
    g.add(RecorderVoice(g.context, 'incident_recorder', DiagnosticStatus.OK, 'recording'))
    snap = g.until(lambda s: (s['recorder'] or {}).get('level') == 'OK', 'the forged OK')
    assert 'LOST' in snap['recorder_alarm']['message']           # ... the LOST stays
    twin = g.add(RecorderVoice(g.context, 'incident_recorder', DiagnosticStatus.OK, 'x'))
    snap = g.until(lambda s: '2 nodes named /incident_recorder' in
                   s['sources'].get('incident recorder', {}).get('marked', ''),
                   'two nodes of one name marked')
    g.remove(twin)
    browser = chromium_driver()
    try:
        browser.get(g.url + '/')
        text = lambda i: browser.find_element(By.ID, i).text  # noqa: E731
        end = time.monotonic() + WAIT_S
        while 'LOST' not in text('recorder') and time.monotonic() < end:
            time.sleep(0.05)
        assert 'LOST' in text('recorder') and 'until acknowledged' in text('recorder')
        assert browser.find_element(By.ID, 'recorder-ack').is_displayed()
        while '/incident_recorder' not in text('sources') and time.monotonic() < end:
            time.sleep(0.05)
        assert '/singularity_monitor' in text('sources')       # each line names its node
    finally:
        browser.quit()
    assert g.ack(None) == 401 and g.ack('wrong-token-wrong-token') == 401
    assert g.get()['recorder_alarm'] is not None
    assert g.ack(g.token) == 200
    assert g.get()['recorder_alarm'] is None


def test_a_status_publisher_that_changed_is_marked(graph) -> None:
    g = graph
    first = g.add(Monitor(g.context, name='singularity_monitor'))
    snap = g.until(lambda s: s['sources'].get('status', {}).get('from') ==
                   '/singularity_monitor', 'the status publisher named')
    assert snap['sources']['status']['marked'] == ''
    snap = g.until(lambda s: 'monitor diagnostics' in s['sources'], 'the monitor line')
    assert snap['sources']['monitor diagnostics']['marked'] == ''
    g.remove(first)                                  # the monitor is gone; another takes over
    g.add(Monitor(g.context, name='impostor'))
    snap = g.until(lambda s: s['sources'].get('status', {}).get('from') == '/impostor',
                   'the new publisher named')
    mark = snap['sources']['status']['marked']
    assert 'publisher changed: was /singularity_monitor, now /impostor' in mark, mark
    snap = g.until(lambda s: 'not the status publisher' not in
                   s['sources'].get('monitor diagnostics', {}).get('marked', 'x') and
                   '2 sources' in s['sources'].get('monitor diagnostics', {}).get('marked', ''),
                   'the monitor line under two names')
