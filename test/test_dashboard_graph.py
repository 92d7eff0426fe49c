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
The dashboard node against a hostile ROS graph (issue 19).

A forging node on the domain publishes statuses, the stop flag and /diagnostics with markup, and
writes an incident folder whose name is markup. Nothing it sends runs in the page (real headless
Chromium) and the page's state is always the API's; an hour-old status is never OK and blanks every
number; a stop topic that falls silent (its DDS deadline missed) reads NO DATA; a bad or exposed
host.
"""

from __future__ import annotations

import json
import pathlib
import socket
import threading
import time
import urllib.request

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from pr_singularity_monitor.dashboard import server
from pr_singularity_monitor.errors import ConfigError
from pr_singularity_monitor.nodes.dashboard import DashboardNode
from pr_singularity_monitor.nodes.qos import DIAGNOSTICS_QOS, STATUS_QOS, STOP_QOS
from pr_singularity_monitor_msgs.msg import SingularityStatus
import pytest
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rosutil import overrides
from std_msgs.msg import Bool
from test_dashboard import chromium_driver

MARKUP_KEY = '<img src=x onerror="window.__xss=1;showState(\'OK\')">_rate_hz'
MARKUP_VALUE = '<img src=x onerror="window.__xss=2"><b>99.0</b>'
MARKUP_INCIDENT = 'incident_<img src=x onerror=window.__xss=3>_<svg onload=window.__xss=4>'


class Forger(Node):
    """Any process on the domain: statuses, the stop flag and /diagnostics as it likes."""

    def __init__(self, context, name: str = 'forger') -> None:
        super().__init__(name, context=context)
        self.status_pub = self.create_publisher(SingularityStatus, '/singularity/status',
                                                STATUS_QOS)
        self.stop_pub = self.create_publisher(Bool, '/singularity/stop', STOP_QOS)
        self.diag_pub = self.create_publisher(DiagnosticArray, '/diagnostics', DIAGNOSTICS_QOS)
        self.stop = False
        self.stamp_offset_s = 0.0
        self.send_stop = True
        self.create_timer(0.02, self.tick)
        self.create_timer(0.05, self.tick_stop)
        self.create_timer(0.5, self.tick_diagnostics)

    def tick(self) -> None:
        msg = SingularityStatus()
        sec, nsec = divmod(int((time.time() + self.stamp_offset_s) * 1e9), 1_000_000_000)
        msg.header.stamp.sec, msg.header.stamp.nanosec = sec, nsec
        msg.stop, msg.level = self.stop, 2 if self.stop else 0
        msg.det_jd, msg.omega_min_deg = 0.05, 12.0
        msg.omega_deg[:] = [12.0] * 6
        msg.dominant_pair[:] = [3, 4]
        msg.reason_text = '<img src=x onerror="window.__xss=5">' if self.stop else 'NONE'
        msg.limits.det_jd_limit, msg.limits.omega_limit_deg = 0.015, 1.8
        msg.speed_scale = 1.0
        msg.time_to_limit_s = float('inf')
        msg.escape_q[:] = [0.5, -0.5, 0.5, -0.5]
        self.status_pub.publish(msg)

    def tick_stop(self) -> None:
        if self.send_stop:
            self.stop_pub.publish(Bool(data=self.stop))

    def tick_diagnostics(self) -> None:
        monitor = DiagnosticStatus(name='/singularity_monitor: Type II singularity', values=[
            KeyValue(key=MARKUP_KEY, value=MARKUP_VALUE),
            KeyValue(key='pose_rate_hz', value='100.0')])
        rec = DiagnosticStatus(name='/incident_recorder: x', level=DiagnosticStatus.ERROR,
                               message='<img src=x onerror="window.__xss=6">1 incident LOST')
        self.diag_pub.publish(DiagnosticArray(status=[monitor, rec]))


class Rig:
    def __init__(self, context, tmp_path: pathlib.Path, **params) -> None:
        self.forger = Forger(context)
        self.dashboard = DashboardNode(context=context, parameter_overrides=overrides({
            'port': 0, 'token_file': str(tmp_path / 'token'),
            'incident_dir': str(tmp_path / 'incidents'), **params}))
        self.executor = SingleThreadedExecutor(context=context)
        self.executor.add_node(self.forger)
        self.executor.add_node(self.dashboard)
        self.port = self.dashboard.port
        self.url = f'http://127.0.0.1:{self.port}'
        self.running = True
        self.thread = threading.Thread(target=self._spin, daemon=True)
        self.thread.start()

    def _spin(self) -> None:
        while self.running:
            self.executor.spin_once(timeout_sec=0.005)

    def get(self, path: str) -> dict:
        with urllib.request.urlopen(self.url + path, timeout=5) as r:
            return json.loads(r.read())

    def wait_state(self, state: str, timeout: float) -> dict:
        end = time.monotonic() + timeout
        while True:
            snap = self.get('/api/status')
            if snap['state'] == state or time.monotonic() > end:
                return snap
            time.sleep(0.02)

    def close(self) -> None:
        self.running = False
        self.thread.join(timeout=5)
        self.executor.shutdown()
        self.dashboard.destroy_node()
        self.forger.destroy_node()


@pytest.fixture()
def rig(ros_context, tmp_path):
    made = []

    def build(**params) -> Rig:
        r = Rig(ros_context, tmp_path, **params)
        made.append(r)
        return r
    yield build
    for r in made:
        r.close()


NUMBERS = ('det_jd', 'omega_min_deg', 'speed_scale', 'time_to_limit_s', 'age_s')


def test_an_hour_old_status_is_no_data_with_every_number_blanked(rig) -> None:
    r = rig()
    assert r.wait_state('OK', 5.0)['state'] == 'OK'
    end = time.monotonic() + 3.0
    while not r.get('/api/status')['inputs'] and time.monotonic() < end:
        time.sleep(0.05)
    assert r.get('/api/status')['inputs']                   # the inputs table is filled
    r.forger.stamp_offset_s = -3600.0                       # fresh receipt, an hour-old stamp
    snap = r.wait_state('NO DATA', 3.0)
    assert snap['state'] == 'NO DATA' and snap['stop'] is True
    for _ in range(20):                                     # and it stays so
        snap = r.get('/api/status')
        assert snap['state'] == 'NO DATA'
        assert all(snap[k] is None for k in NUMBERS) and snap['inputs'] == {}
        assert snap['omega_deg'] == [None] * 6
        time.sleep(0.02)


def test_a_silent_stop_topic_reads_no_data(rig) -> None:
    """
    Check that a stop flag whose publisher falls silent reads NO DATA, never the last False.

    Statuses keep coming but the stop flag's publisher falls silent: the DDS deadline (0.1 s)
    is missed and the dashboard shows NO DATA, never the last False; back when it returns.
    """
    r = rig()
    assert r.wait_state('OK', 5.0)['state'] == 'OK'
    r.forger.send_stop = False
    snap = r.wait_state('NO DATA', 3.0)
    assert snap['state'] == 'NO DATA' and 'deadline' in snap['reason_text']
    time.sleep(0.3)
    assert r.get('/api/status')['state'] == 'NO DATA'
    r.forger.send_stop = True
    assert r.wait_state('OK', 3.0)['state'] == 'OK'


def test_a_destroyed_stop_publisher_reads_no_data(rig) -> None:
    r = rig()
    assert r.wait_state('OK', 5.0)['state'] == 'OK'
    r.forger.send_stop = False
    r.forger.destroy_publisher(r.forger.stop_pub)           # the monitor's flag is gone
    assert r.wait_state('NO DATA', 3.0)['state'] == 'NO DATA'


def hold_event_streams(port: int, count: int) -> list[socket.socket]:
    socks = []
    for _ in range(count):
        sock = socket.create_connection(('127.0.0.1', port), timeout=5)
        sock.sendall(f'GET /api/events HTTP/1.1\r\nHost: 127.0.0.1:{port}\r\n\r\n'.encode())
        assert sock.recv(64).startswith(b'HTTP/1.1 200')
        socks.append(sock)
    return socks


def test_markup_from_the_graph_and_the_disk_never_runs_in_the_page(rig, tmp_path) -> None:
    from selenium.webdriver.common.by import By
    folder = tmp_path / 'incidents' / MARKUP_INCIDENT
    folder.mkdir(parents=True)
    (folder / 'metadata.yaml').write_text('x: 1\n')
    browser = chromium_driver()
    r = rig()
    try:
        r.forger.stop = True                                # the monitor holds STOP
        assert r.wait_state('STOP', 5.0)['state'] == 'STOP'
        # every event-stream slot taken: the page is refused (503), shows the API's state by
        # polling /api/status meanwhile, and retries the stream
        streams = hold_event_streams(r.port, server.MAX_EVENT_CLIENTS)
        browser.get(r.url + '/')
        text = lambda i: browser.find_element(By.ID, i).text  # noqa: E731

        def page_state(want: str, timeout: float) -> str:
            end = time.monotonic() + timeout
            while text('state') != want and time.monotonic() < end:
                time.sleep(0.05)
            return text('state')
        assert page_state('STOP', 5.0) == 'STOP'            # by polling, no stream free
        assert 'polling' in text('connection')
        for sock in streams:
            sock.close()
        end = time.monotonic() + 8.0                        # it retried and got a stream
        while text('connection') != 'connected' and time.monotonic() < end:
            time.sleep(0.05)
        assert text('connection') == 'connected' and text('state') == 'STOP'
        browser.execute_script(                             # the page itself obeys the CSP
            "window.__csp = []; document.addEventListener('securitypolicyviolation',"
            ' (e) => window.__csp.push(e.violatedDirective));')
        end = time.monotonic() + 3.0                        # the inputs and incidents drawn
        while time.monotonic() < end and (MARKUP_KEY not in text('inputs') or
                                          '<img' not in text('incidents')):
            time.sleep(0.05)
        for _ in range(10):
            assert text('state') == r.get('/api/status')['state'] == 'STOP'
            time.sleep(0.1)
        assert browser.execute_script('return window.__xss') is None
        assert browser.execute_script('return window.__csp') == []
        assert browser.execute_script(
            "return document.querySelectorAll('img, svg, b, script:not([src])').length") == 0
        assert MARKUP_KEY in text('inputs') and MARKUP_VALUE in text('inputs')   # as text
        assert MARKUP_INCIDENT in text('incidents')
        assert 'LOST' in text('recorder') and '<img' in text('recorder')
        assert '<img' in text('reason')
        r.forger.stamp_offset_s = -3600.0                   # an old status: blanked
        assert page_state('NO DATA', 3.0) == 'NO DATA'
        for i in ('det-jd', 'omega-min', 'speed-scale', 'time-to-limit', 'age', 'dominant-pair'):
            assert text(i) == '-', i
        assert text('inputs') == 'no current data' and text('bars') == ''
        assert browser.execute_script('return window.__xss') is None
    finally:
        browser.quit()


def test_an_empty_or_unparsable_host_is_a_start_up_error(ros_context, tmp_path) -> None:
    for host in ('', 'not an address', 'example.org'):
        with pytest.raises(ConfigError, match='host'):
            DashboardNode(context=ros_context, parameter_overrides=overrides({
                'host': host, 'port': 0, 'token_file': str(tmp_path / 't')}))


def test_an_empty_host_in_a_params_file_is_refused(ros_context_factory, tmp_path) -> None:
    params = tmp_path / 'p.yaml'
    params.write_text('singularity_dashboard:\n  ros__parameters:\n    host: ""\n    port: 0\n'
                      f'    token_file: {tmp_path / "t"}\n')
    context = ros_context_factory(['--ros-args', '--params-file', str(params)])
    with pytest.raises(ConfigError, match='empty'):
        DashboardNode(context=context)


class _Lines:
    """
    A logger stand-in that keeps every line.

    rclpy's logger ties a call site to one severity, so nothing is passed on.
    """

    def __init__(self, inner, lines: list) -> None:
        self.inner, self.lines = inner, lines

    def __getattr__(self, level: str):
        def log(message: str, *a, **kw):
            self.lines.append((level, message))
            return True
        return log


def test_a_non_loopback_address_logs_who_can_reach_the_page(ros_context, tmp_path) -> None:
    lines: list = []

    class Logged(DashboardNode):
        def get_logger(self):
            return _Lines(super().get_logger(), lines)
    node = Logged(context=ros_context, parameter_overrides=overrides({
        'host': '0.0.0.0', 'port': 0, 'token_file': str(tmp_path / 't')}))
    try:
        warnings = [m for level, m in lines if level in ('warning', 'warn')]
        assert len(warnings) == 1 and 'every network' in warnings[0] and 'TLS' in warnings[0]
    finally:
        node.destroy_node()
    lines.clear()
    node = Logged(context=ros_context, parameter_overrides=overrides({
        'port': 0, 'token_file': str(tmp_path / 't')}))
    try:
        assert not [m for level, m in lines if level in ('warning', 'warn')]
    finally:
        node.destroy_node()


def test_a_symlinked_incident_folder_is_neither_listed_nor_served(ros_context, tmp_path) -> None:
    from pr_singularity_monitor.incidents import recorder
    root = tmp_path / 'incidents'
    real = tmp_path / 'elsewhere'
    real.mkdir()
    (real / 'metadata.yaml').write_text('x: 1\n')
    root.mkdir()
    name = recorder.incident_name(1_797_000_000_000_000_000, 'DET_BELOW_LIMIT')
    (root / name).symlink_to(real)
    node = DashboardNode(context=ros_context, parameter_overrides=overrides({
        'port': 0, 'token_file': str(tmp_path / 't'), 'incident_dir': str(root)}))
    try:
        assert node.incident_path(name) is None and recorder.listing(root) == []
        (root / name).unlink()
        (root / name).mkdir()
        (root / name / 'metadata.yaml').symlink_to(real / 'metadata.yaml')
        assert node.incident_path(name) is None                  # nor a linked metadata file
        (root / name / 'metadata.yaml').unlink()
        (root / name / 'metadata.yaml').write_text('x: 1\n')
        assert node.incident_path(name) == root / name
        assert [i['name'] for i in recorder.listing(root)] == [name]
    finally:
        node.destroy_node()


def test_a_second_publisher_never_makes_the_page_show_its_state(rig, ros_context) -> None:
    """
    The monitor holds STOP; a forger joins and publishes OK statuses and a False stop flag.

    The dashboard cannot tell which is the monitor: NO DATA (never OK) while both publish, the
    monitor's STOP again once the forger is gone.
    """
    r = rig()
    r.forger.stop = True                                    # (this one plays the monitor)
    assert r.wait_state('STOP', 5.0)['state'] == 'STOP'
    fake = Forger(ros_context, name='singularity_monitor')  # any name: the graph checks none
    r.executor.add_node(fake)
    try:
        seen = set()
        end = time.monotonic() + 2.0
        while time.monotonic() < end:
            seen.add(r.get('/api/status')['state'])
            time.sleep(0.01)
        assert 'OK' not in seen and 'NO DATA' in seen, seen
        snap = r.get('/api/status')
        assert snap['state'] == 'NO DATA' and 'publish' in snap['reason_text']
    finally:
        r.executor.remove_node(fake)
        fake.destroy_node()
    assert r.wait_state('STOP', 5.0)['state'] == 'STOP'
