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
The dashboard: its state, the token, the HTTP API and the page.

Its state (never a stale OK), the token, the HTTP API with a real monitor (reset refused
without / with a wrong token, accepted with the right one when safe), and the page in a real
headless Chromium (selenium) while a test publisher runs, with screenshots of each state under
build/dashboard/.
"""

from __future__ import annotations

import json
import math
import os
import pathlib
import shutil
import stat
import threading
import time
import urllib.error
import urllib.request

import numpy as np
from pr_singularity_monitor.dashboard import auth
from pr_singularity_monitor.dashboard.state import DashboardState, way_out
from pr_singularity_monitor.kinematics import Robot
from pr_singularity_monitor.nodes.dashboard import DashboardNode
from pr_singularity_monitor.nodes.monitor import MonitorNode
import pytest
from rclpy.executors import SingleThreadedExecutor
from rosutil import JUMPY, overrides, PATIENT, Probe, WAIT_S

SAFE = np.array([0.1, 0.7, 0.0, 0.0])                                        # r ~ 1.39: OK
UNSAFE = np.array([0.087, 0.705, math.radians(-3.93), math.radians(3.38)])   # below: STOP
NEAR = SAFE + 0.6 * (UNSAFE - SAFE)                                          # r ~ 1.08: WARN
SHOTS = pathlib.Path(__file__).resolve().parents[1] / 'build' / 'dashboard'
RELAXED = {**PATIENT, **JUMPY, 'reset_window_s': 0.2}
"""No stall of this machine can latch a stale stop in the monitor (rosutil.PATIENT): these tests
are about the dashboard's states, API and page, not the monitor's timeouts."""


# --- pure -------------------------------------------------------------------------------------

class FakeClock:
    def __init__(self) -> None:
        self.t = 100.0

    def __call__(self) -> float:
        return self.t


def fields(stop: bool = False, level: str = 'OK', stamp: float = 100.0) -> dict:
    return {'stop': stop, 'level': level, 'det_jd': 0.02, 'omega_deg': [10.0] * 6,
            'omega_min_deg': 10.0, 'dominant_pair': '3-4', 'reason_text': 'NONE', 'stamp': stamp,
            'escape_q': [0.5, -0.5, 0.5, -0.5]}


def test_silence_reads_no_data_never_a_stale_ok() -> None:
    clock = FakeClock()
    s = DashboardState(stale_after_s=0.5, clock=clock, node_clock=clock)
    assert s.snapshot()['state'] == 'NO DATA' and s.snapshot()['stop'] is True
    s.on_status(fields())
    s.on_stop(False)
    assert s.snapshot()['state'] == 'OK' and s.snapshot()['stop'] is False
    clock.t += 0.6
    snap = s.snapshot()
    assert snap['state'] == 'NO DATA' and snap['stop'] is True and snap['level'] == 'STOP'
    s.on_status(fields(stamp=clock.t))
    assert s.state() == 'OK'
    s.on_stop(True)                      # the latched flag wins over an OK status
    assert s.state() == 'STOP' and s.snapshot()['level'] == 'STOP'


def test_way_out_in_words() -> None:
    text = way_out([0.9, -0.3, 0.1, 0.3], stop=True)
    assert text.startswith('way out: lengthen actuator 1 (q13), shorten actuator 2 (q23), '
                           'lengthen actuator 4 (q42)')
    assert 'no way out' in way_out([None] * 4, stop=True)
    assert way_out([math.nan] * 4, stop=False) == ''


def test_token_file_is_created_0600_and_checked(tmp_path) -> None:
    path = tmp_path / 'token'
    token = auth.load_or_create(path)
    assert stat.S_IMODE(path.stat().st_mode) == 0o600 and len(token) >= 32
    assert auth.load_or_create(path) == token                      # kept across starts
    assert auth.authorized(f'Bearer {token}', token)
    assert not auth.authorized('Bearer wrong', token)
    assert not auth.authorized(token, token)                      # no scheme
    assert not auth.authorized(None, token)
    assert auth.authorized(f'bearer  {token}', token)            # the scheme in any case
    assert not auth.authorized('Bearer ', token) and not auth.authorized(f'Basic {token}', token)
    os.chmod(path, 0o644)
    with pytest.raises(PermissionError):
        auth.load_or_create(path)


# --- a real monitor, the dashboard node, HTTP ------------------------------------------------

PACE_S = 1.0
"""Longest wait of the graph's sender for the monitor's receipt of a joint state before it sends
its pose, and for a pose's status before the next pair (a test that silences the monitor's
answers must not silence its input)."""


class Graph:
    """Monitor + dashboard + probe on one executor spun by a background thread."""

    def __init__(self, context, tmp_path: pathlib.Path, robot: Robot, allow_reset: bool) -> None:
        self.robot = robot
        self.monitor = MonitorNode(context=context, parameter_overrides=overrides(
            {'state_file': str(tmp_path / 'state.json'), **RELAXED}))
        self.dashboard = DashboardNode(context=context, parameter_overrides=overrides({
            'port': 0, 'allow_reset': allow_reset, 'token_file': str(tmp_path / 'token'),
            'incident_dir': str(tmp_path / 'incidents')}))
        self.token = (tmp_path / 'token').read_text().strip()
        self.probe = Probe(context)
        self.executor = SingleThreadedExecutor(context=context)
        for node in (self.monitor, self.dashboard, self.probe):
            self.executor.add_node(node)
        self.url = f'http://127.0.0.1:{self.dashboard.port}'
        self.pose = self.current = SAFE
        self.sending = True
        self.running = True
        self.thread = threading.Thread(target=self._spin, daemon=True)
        self.thread.start()

    def _spin(self) -> None:
        """
        Send a pair every 10 ms, each step waiting (at most PACE_S) for the step before.

        The joint state first; its pose (the same stamp) once the monitor has received that
        joint state; the next pair once the pose has its status. A process starved by a busy
        machine otherwise has its pose judged before its joint state and paired with the one
        before it, or queues poses while the joints' queue drops: the monitor rightly rejects
        a pose 1-1.7 s from its joint state (a stale stop).
        """
        next_send = waited_at = time.monotonic()
        pose_pending = None          # (stamp, pose) of a joint state sent, its pose not yet
        joints_mark = status_mark = 0
        while self.running:
            self.executor.spin_once(timeout_sec=0.002)
            now = time.monotonic()
            late = now - waited_at > PACE_S
            if pose_pending is not None:
                if self.monitor.core.joints.received > joints_mark or late:
                    self.probe.send_pose(pose_pending[1], pose_pending[0])
                    pose_pending, status_mark, waited_at = None, len(self.probe.status), now
                continue
            judged = len(self.probe.status) > status_mark or late
            if self.sending and now >= next_send and judged:
                # the platform moves to self.pose at about 0.1 m/s (1 mm per 10 ms): a jump
                # would pair a new pose with the previous joint state (IK_MISMATCH)
                delta = self.pose - self.current
                size = float(np.linalg.norm(delta[:2]) + 0.3 * np.linalg.norm(delta[2:]))
                self.current = self.current + (delta if size <= 1e-3 else delta * 1e-3 / size)
                pose_pending = (time.time_ns(), self.current)   # one stamp for the pair
                joints_mark, waited_at = self.monitor.core.joints.received, now
                self.probe.send_joints(self.robot.inverse(self.current)[0], pose_pending[0])
                next_send += 0.01
            elif not self.sending:
                next_send = now

    def get(self, path: str) -> dict:
        with urllib.request.urlopen(self.url + path, timeout=5) as r:
            return json.loads(r.read())

    def reset(self, token: str | None) -> tuple[int, dict]:
        req = urllib.request.Request(self.url + '/api/reset', method='POST', data=b'')
        if token is not None:
            req.add_header('Authorization', f'Bearer {token}')
        try:
            with urllib.request.urlopen(req, timeout=10) as r:
                return r.status, json.loads(r.read())
        except urllib.error.HTTPError as err:
            return err.code, json.loads(err.read())

    def wait_clean(self) -> None:
        """
        Wait until the monitor holds both inputs clean for longer than its reset window.

        Read from the monitor itself (in this process; its steady clock is time.monotonic()'s),
        so that a reset then must succeed however late the sending thread ran.
        """
        window = RELAXED['reset_window_s']
        core = self.monitor.core
        end = time.monotonic() + WAIT_S

        def clean() -> bool:
            now = time.monotonic()
            return all(s.clean_since is not None and now - s.clean_since > window + 0.05
                       and s.clean_count >= 3 for s in (core.pose, core.joints))
        while not clean() and time.monotonic() < end:
            time.sleep(0.02)
        assert clean(), 'the inputs never held clean for the reset window'

    def wait_state(self, state: str, timeout: float) -> bool:
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            if self.get('/api/status')['state'] == state:
                return True
            time.sleep(0.02)
        return False

    def close(self) -> None:
        self.running = False
        self.thread.join(timeout=5)
        self.executor.shutdown()
        for node in (self.probe, self.dashboard, self.monitor):
            node.destroy_node()


@pytest.fixture()
def graph(ros_context, tmp_path, robot: Robot):
    made = []

    def build(allow_reset: bool = True) -> Graph:
        g = Graph(ros_context, tmp_path, robot, allow_reset)
        made.append(g)
        return g
    yield build
    for g in made:
        g.close()


def reach_ok(g: Graph) -> None:
    """From the start-up stop to OK by itself (RELAXED: no stall latches a stale stop)."""
    assert g.wait_state('OK', WAIT_S), g.get('/api/status')['reason_text']


def test_api_status_and_the_guarded_reset(graph) -> None:
    g = graph()
    reach_ok(g)
    s = g.get('/api/status')
    for key in ('stop', 'level', 'det_jd', 'omega_deg', 'omega_min_deg', 'dominant_pair',
                'reason_text', 'stamp', 'age_s'):
        assert key in s
    assert s['level'] == 'OK' and s['stop'] is False and len(s['omega_deg']) == 6
    assert s['dominant_pair'] == '3-4' and 0 <= s['age_s'] < WAIT_S   # (how late it ran)
    g.pose = UNSAFE
    assert g.wait_state('STOP', WAIT_S)
    g.pose = SAFE
    g.wait_clean()
    assert g.get('/api/status')['stop'] is True                    # latched
    code, body = g.reset(None)
    assert code == 401 and body['success'] is False
    code, body = g.reset('not-the-token')
    assert code == 401
    assert g.get('/api/status')['stop'] is True
    code, body = g.reset(g.token)
    assert code == 200 and body['success'] is True, body
    assert g.wait_state('OK', WAIT_S)
    g.pose = UNSAFE                                                # reset refused while unsafe
    assert g.wait_state('STOP', WAIT_S)
    code, body = g.reset(g.token)
    assert code == 200 and body['success'] is False and 'refused' in body['message']


def test_reset_is_forbidden_unless_allowed(graph) -> None:
    g = graph(allow_reset=False)
    code, body = g.reset(g.token)
    assert code == 403 and body['success'] is False
    import http.client
    import urllib.parse
    url = urllib.parse.urlsplit(g.url)
    conn = http.client.HTTPConnection(url.hostname, url.port, timeout=10)
    conn.putrequest('POST', '/api/reset')
    conn.putheader('Content-Length', 'not-a-number')
    conn.endheaders()
    assert conn.getresponse().status == 400                        # a clear error, no crash
    conn.close()
    assert 'state' in g.get('/api/status')                         # and the server still serves


def test_the_dashboard_binds_to_loopback_by_default(ros_context, tmp_path) -> None:
    node = DashboardNode(context=ros_context, parameter_overrides=overrides({
        'port': 0, 'token_file': str(tmp_path / 't')}))
    try:
        assert node.http.server_address[0] == '127.0.0.1'
    finally:
        node.destroy_node()


# --- the page in a real browser ---------------------------------------------------------------

def chromium_driver():
    from selenium import webdriver          # installed by make setup (requirements.lock)
    from selenium.webdriver.chrome.options import Options
    from selenium.webdriver.chrome.service import Service
    binary = shutil.which('chromium') or shutil.which('chromium-browser')
    driver = shutil.which('chromedriver')
    assert binary and driver, 'make setup installs chromium and chromium-driver (README)'
    options = Options()
    options.binary_location = binary
    for arg in ('--headless=new', '--no-sandbox', '--disable-gpu', '--disable-dev-shm-usage',
                '--window-size=1280,1500'):
        options.add_argument(arg)
    return webdriver.Chrome(service=Service(driver), options=options)


SHOWN_S = 10.0
"""Bound of how late the page shows a change beside a saturated CPU (idle: ~0.1 s for a stop,
~1 s for the silence rule); the server's state it shows is held on a fake clock above."""


def test_the_page_in_headless_chromium(graph) -> None:
    from selenium.webdriver.common.by import By
    g = graph()
    SHOTS.mkdir(parents=True, exist_ok=True)
    browser = chromium_driver()          # first: its start-up load can stall the graph
    try:
        reach_ok(g)
        browser.get(g.url + '/')
        text = lambda i: browser.find_element(By.ID, i).text  # noqa: E731

        def wait_for(state: str, timeout: float) -> float:
            start = time.monotonic()
            while time.monotonic() - start < timeout:
                if text('state') == state:
                    return time.monotonic() - start
                time.sleep(0.02)
            raise AssertionError(f"#state is {text('state')!r}, not {state!r}")

        wait_for('OK', WAIT_S)

        def shoot(state: str, name: str) -> None:
            """Save the screenshot of state: taken again until it shows state before and after."""
            drawn = 'return [shownState, changedAt]'     # (app.js: changes on every change)
            end = time.monotonic() + WAIT_S
            while time.monotonic() < end:
                before = browser.execute_script(drawn)
                if before[0] == state:
                    browser.save_screenshot(str(SHOTS / f'dashboard-{name}.png'))
                    if browser.execute_script(drawn) == before:
                        return
                time.sleep(0.05)
            raise AssertionError(f'no screenshot of {state}')

        def det_shown() -> bool:               # the page and the API on the same status
            shown = text('det-jd')
            return shown != '-' and float(shown) == pytest.approx(
                abs(g.get('/api/status')['det_jd']), abs=2e-4)

        def ok_drawn() -> bool:                # all at once (a stall of the graph blanks them)
            omega = text('omega-min')
            return det_shown() and len(omega.split('.')[-1]) >= 2 and '.' in omega and \
                text('dominant-pair') == '3-4' and text('state') == 'OK'
        end = time.monotonic() + WAIT_S
        while not (drawn := ok_drawn()) and time.monotonic() < end:
            time.sleep(0.05)
        assert drawn, (text('det-jd'), text('omega-min'), text('dominant-pair'))
        shoot('OK', 'ok')
        g.pose = NEAR
        wait_for('WARN', WAIT_S)                   # PREDICTED on the way, then the band
        end = time.monotonic() + WAIT_S
        while not np.allclose(g.current, NEAR) and time.monotonic() < end:
            time.sleep(0.02)
        time.sleep(0.3)
        wait_for('WARN', WAIT_S)
        shoot('WARN', 'warn')
        g.pose = UNSAFE
        flag_at = None
        start = time.monotonic()
        while flag_at is None and time.monotonic() - start < WAIT_S:   # the stop flag rises
            if g.probe.last_stop() is True:
                flag_at = time.monotonic()
            time.sleep(0.005)
        assert flag_at is not None
        wait_for('STOP', WAIT_S)
        shown = time.monotonic() - flag_at
        print(f'STOP shown {shown:.3f} s after the flag')     # idle: ~0.1 s
        assert shown <= SHOWN_S, f'STOP shown {shown:.1f} s after the flag'
        end = time.monotonic() + SHOWN_S               # the page fills its fields in turn
        while 'way out' not in text('way-out') and time.monotonic() < end:
            time.sleep(0.05)
        assert 'way out' in text('way-out')            # ('way out: ...' or 'no way out')
        while 'BELOW_LIMIT' not in text('reason') and time.monotonic() < end:
            time.sleep(0.05)
        assert 'BELOW_LIMIT' in text('reason')
        shoot('STOP', 'stop')
        g.sending = False                                   # the inputs stop
        wait_for('NO DATA', WAIT_S)
        assert text('det-jd') == '-' and text('omega-min') == '-'   # no stale numbers
        assert text('inputs') == 'no current data' and g.get('/api/status')['inputs'] == {}
        shoot('NO DATA', 'nodata')
        assert browser.execute_script(
            "return [...document.querySelectorAll('script[src],link[href]')]"
            '.every(e => (e.src || e.href).startsWith(location.origin))')   # no CDN
        g.sending = True                                    # inputs back: the stop is latched
        wait_for('STOP', WAIT_S)
        browser.execute_script('window.dashboardEvents.close()')     # the push goes silent
        silent = wait_for('NO DATA', WAIT_S)
        # the page's own 1 s silence rule (a JS timer: how late it runs is the browser's
        # scheduling; idle ~1 s): NO DATA follows the silence, it is not shown before it
        print(f'NO DATA {silent:.3f} s after the push went silent')
        assert silent <= SHOWN_S, silent
    finally:
        browser.quit()
    for name in ('ok', 'warn', 'stop', 'nodata'):
        assert (SHOTS / f'dashboard-{name}.png').stat().st_size > 10_000


def test_incidents_are_listed_and_served(graph, tmp_path) -> None:
    import io
    import zipfile

    from rclpy.serialization import serialize_message
    from std_msgs.msg import Bool

    from pr_singularity_monitor.incidents import recorder
    g = graph()
    root = tmp_path / 'incidents'
    root.mkdir()
    name = recorder.incident_name(1_797_000_000_000_000_000, 'DET_BELOW_LIMIT')
    recorder.write_incident(root / name, [recorder.Sample(
        1_797_000_000_000_000_000, '/singularity/stop', 'std_msgs/msg/Bool',
        serialize_message(Bool(data=True)))], {'reason': 'DET_BELOW_LIMIT'})
    listed = g.get('/api/incidents')['incidents']
    assert [i['name'] for i in listed] == [name]
    assert listed[0]['reason'] == 'DET_BELOW_LIMIT' and listed[0]['size_bytes'] > 0
    with urllib.request.urlopen(f'{g.url}/api/incidents/{name}.zip', timeout=5) as r:
        archive = zipfile.ZipFile(io.BytesIO(r.read()))
    assert f'{name}/metadata.yaml' in archive.namelist()
    for bad in ('../state.json', 'incident_nope', '%2e%2e%2fstate.json'):
        with pytest.raises(urllib.error.HTTPError) as err:
            urllib.request.urlopen(f'{g.url}/api/incidents/{bad}', timeout=5)
        assert err.value.code == 404


@pytest.mark.parametrize('module, file', [('dashboard', 'dashboard.yaml'),
                                          ('incident_recorder', 'incident_recorder.yaml')])
def test_parameter_files_list_every_parameter(module: str, file: str) -> None:
    import importlib

    import yaml
    from ament_index_python.packages import get_package_share_directory
    node = importlib.import_module(f'pr_singularity_monitor.nodes.{module}')
    path = pathlib.Path(get_package_share_directory('pr_singularity_monitor')) / 'config' / file
    values = next(iter(yaml.safe_load(path.read_text()).values()))['ros__parameters']
    assert set(values) == {spec.name for spec in node.PARAMETERS}
    for spec in node.PARAMETERS:
        assert values[spec.name] == spec.default, spec.name


def test_events_are_pushed_at_most_30_per_second(graph) -> None:
    """
    Statuses arrive at 100 Hz; the event stream carries at most 30 a second (plus the first).

    Each one is JSON with a state.
    """
    g = graph()
    reach_ok(g)
    events = 0
    with urllib.request.urlopen(g.url + '/api/events', timeout=5) as stream:
        end = time.monotonic() + 1.0
        while time.monotonic() < end:
            line = stream.readline().decode()
            if line.startswith('data: '):
                assert json.loads(line[6:])['state'] in ('OK', 'WARN', 'STOP', 'NO DATA')
                events += 1
    # at most 30 a second (plus the first) however the machine runs; statuses come at ~100 Hz,
    # so some arrive even when this process is starved
    assert 1 <= events <= 32, events
