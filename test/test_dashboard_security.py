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
The dashboard's HTTP server under attack (issue 19), without ROS.

A real server on loopback fed by a DashboardState. Security headers, a foreign Host (DNS
rebinding), a cross-origin POST, a request hidden in an over-long body, the event rate under a
flapping state, the event-stream cap, a connection flood under a low fd limit (in a
subprocess), symlinks in incident folders, and freshness from the stamp with every number
blanked under NO DATA.
"""

from __future__ import annotations

import json
import os
import pathlib
import re
import select
import socket
import subprocess
import sys
import threading
import time
import urllib.request
import zipfile

from pr_singularity_monitor.dashboard import server
from pr_singularity_monitor.dashboard.state import DashboardState
import pytest

TOKEN = 'a-test-token-of-more-than-16-chars'
NUMBERS = ('det_jd', 'omega_min_deg', 'speed_scale', 'time_to_limit_s', 'age_s',
           'received_age_s', 'det_jd_limit', 'omega_limit_deg')


def status(level: str = 'OK', stop: bool = False, stamp: float | None = None) -> dict:
    return {'stop': stop, 'level': level, 'det_jd': 0.05, 'omega_deg': [10.0] * 6,
            'omega_min_deg': 10.0, 'dominant_pair': '3-4', 'reason': 0, 'reason_text': 'NONE',
            'stamp': time.time() if stamp is None else stamp, 'det_jd_limit': 0.015,
            'omega_limit_deg': 1.8, 'warn_margin': 0.2, 'speed_scale': 1.0,
            'time_to_limit_s': 'inf', 'escape_q': [0.5, -0.5, 0.5, -0.5]}


class Served:
    """A real DashboardServer on 127.0.0.1 with a fed state; records resets and log lines."""

    def __init__(self, tmp: pathlib.Path, **kw) -> None:
        self.state = DashboardState(stale_after_s=0.5)
        self.resets: list[int] = []
        self.logs: list[str] = []
        self.root = tmp / 'incidents'
        self.root.mkdir(exist_ok=True)

        def incident_path(name: str) -> pathlib.Path | None:
            folder = self.root / name
            return folder if folder.is_dir() and not folder.is_symlink() else None
        backend = server.Backend(self.state, self._reset, True, TOKEN, lambda: [],
                                 incident_path, self.logs.append)
        self.http = server.make_server('127.0.0.1', 0, backend, **kw)
        self.port = self.http.server_address[1]
        self.host = f'127.0.0.1:{self.port}'
        server.serve_in_thread(self.http)

    def _reset(self) -> tuple[bool, str]:
        self.resets.append(1)
        return True, 'reset done'

    def feed(self, level: str = 'OK') -> None:
        self.state.on_status(status(level))
        self.state.on_stop(False)

    def raw(self, data: bytes, timeout: float = 3.0) -> bytes:
        """Send data on one connection; everything the server answers until it closes."""
        with socket.create_connection(('127.0.0.1', self.port), timeout=timeout) as sock:
            sock.sendall(data)
            out = b''
            end = time.monotonic() + timeout
            while time.monotonic() < end:
                try:
                    chunk = sock.recv(65536)
                except (TimeoutError, ConnectionResetError):
                    break
                if not chunk:
                    break
                out += chunk
            return out

    def request(self, method: str, path: str, headers: dict[str, str] | None = None,
                body: bytes = b'') -> tuple[int, dict[str, str], bytes]:
        import http.client
        conn = http.client.HTTPConnection('127.0.0.1', self.port, timeout=5)
        try:
            conn.putrequest(method, path, skip_host=True, skip_accept_encoding=True)
            hdrs = {'Host': self.host, 'Content-Length': str(len(body)), **(headers or {})}
            for k, v in hdrs.items():
                if v is not None:
                    conn.putheader(k, v)
            conn.endheaders(body or None)
            r = conn.getresponse()
            return r.status, {k.lower(): v for k, v in r.getheaders()}, r.read()
        finally:
            conn.close()

    def close(self) -> None:
        self.http.stop()


@pytest.fixture()
def served(tmp_path):
    made = []

    def build(**kw) -> Served:
        s = Served(tmp_path, **kw)
        made.append(s)
        return s
    yield build
    for s in made:
        s.close()


# --- 14: headers --------------------------------------------------------------------------

def test_security_headers_on_every_answer(served) -> None:
    s = served()
    s.feed()
    for path in ('/', '/static/app.js', '/api/status', '/api/incidents', '/nope'):
        code, headers, _ = s.request('GET', path)
        csp = headers.get('content-security-policy', '')
        assert "default-src 'self'" in csp and "frame-ancestors 'none'" in csp, path
        assert "'unsafe-inline'" not in csp and "'unsafe-eval'" not in csp
        assert headers.get('x-content-type-options') == 'nosniff'
        assert headers.get('x-frame-options') == 'DENY'
        assert headers.get('referrer-policy') == 'no-referrer'
        assert 'python' not in headers.get('server', '').lower(), headers.get('server')
    # the standard library's own error page (a malformed request line) gets them too
    answer = s.raw(b'GET / HTTP/1.1 junk\r\n\r\n').decode('latin-1')
    assert answer.startswith('HTTP/1.') and 'X-Frame-Options: DENY' in answer
    assert 'Python' not in answer
    page = (server.STATIC / 'index.html').read_text()        # nothing the CSP would block
    assert '<script>' not in page and 'style=' not in page
    assert re.search(r'\son[a-z]+\s*=', page) is None


# --- 3: DNS rebinding ---------------------------------------------------------------------

@pytest.mark.parametrize('host', ['evil.example:{port}', 'evil.example', '127.0.0.1.evil:{port}',
                                  '127.0.0.1:1', 'localhost:{port}.evil', '', None,
                                  '[::1]x:{port}'])
def test_a_foreign_host_gets_no_data(served, host) -> None:
    s = served()
    s.feed()
    headers = {'Host': None if host is None else host.format(port=s.port)}
    for path in ('/', '/api/status', '/api/incidents', '/api/events'):
        code, _, body = s.request('GET', path, headers)
        assert code in (421, 403), (path, code)
        assert b'"state"' not in body and b'<html' not in body.lower()
    code, _, _ = s.request('POST', '/api/reset', {**headers, 'Authorization': f'Bearer {TOKEN}'})
    assert code in (421, 403) and not s.resets


@pytest.mark.parametrize('host', ['127.0.0.1:{port}', 'localhost:{port}', 'LOCALHOST:{port}',
                                  '[::1]:{port}'])
def test_loopback_names_are_served(served, host) -> None:
    s = served()
    s.feed()
    code, _, body = s.request('GET', '/api/status', {'Host': host.format(port=s.port)})
    assert code == 200 and json.loads(body)['state'] == 'OK'


# --- 4: cross-origin POST, over-long body -------------------------------------------------

@pytest.mark.parametrize('headers', [{'Origin': 'http://evil.example'}, {'Origin': 'null'},
                                     {'Origin': 'http://127.0.0.1:1'},
                                     {'Sec-Fetch-Site': 'cross-site'},
                                     {'Origin': '{own}', 'Sec-Fetch-Site': 'same-site'}])
def test_a_cross_origin_post_is_refused(served, headers) -> None:
    s = served()
    headers = {k: v.format(own=f'http://{s.host}') for k, v in headers.items()}
    code, _, body = s.request('POST', '/api/reset',
                              {**headers, 'Authorization': f'Bearer {TOKEN}'})
    assert code == 403 and not s.resets and json.loads(body)['success'] is False


def test_a_same_origin_post_with_the_token_resets(served) -> None:
    s = served()
    code, _, body = s.request('POST', '/api/reset', {'Origin': f'http://{s.host}',
                                                     'Sec-Fetch-Site': 'same-origin',
                                                     'Authorization': f'Bearer {TOKEN}'})
    assert code == 200 and json.loads(body)['success'] is True and s.resets == [1]
    code, _, _ = s.request('POST', '/api/reset', {'Authorization': f'Bearer {TOKEN}'})
    assert code == 200 and len(s.resets) == 2               # curl: no Origin, allowed


def reset_request(host: str, body: bytes = b'', extra: str = '') -> bytes:
    return (f'POST /api/reset HTTP/1.1\r\nHost: {host}\r\nAuthorization: Bearer {TOKEN}\r\n'
            f'Content-Type: text/plain\r\n{extra}Content-Length: {len(body)}\r\n\r\n'
            ).encode() + body


@pytest.mark.parametrize('size', [65536, 4097, 1 << 20])
def test_a_request_hidden_in_an_over_long_body_is_never_answered(served, size) -> None:
    s = served()
    hidden = reset_request(s.host)
    body = b'x' * (size - len(hidden)) + hidden if size > len(hidden) else hidden
    answer = s.raw(reset_request(s.host, body) + reset_request(s.host))
    assert answer.count(b'HTTP/1.1 ') == 1, answer[:400]
    assert answer.startswith(b'HTTP/1.1 413') and not s.resets


def test_chunked_bodies_and_bad_lengths_are_refused_and_closed(served) -> None:
    s = served()
    hidden = reset_request(s.host)
    chunked = (f'POST /api/reset HTTP/1.1\r\nHost: {s.host}\r\nTransfer-Encoding: chunked\r\n'
               f'\r\n{len(hidden):x}\r\n').encode() + hidden + b'\r\n0\r\n\r\n'
    for data in (chunked, reset_request(s.host, extra='Content-Length: 5\r\n') + hidden,
                 reset_request(s.host).replace(b'Content-Length: 0', b'Content-Length: -1') +
                 hidden):
        answer = s.raw(data)
        assert answer.count(b'HTTP/1.1 ') == 1 and answer[9:12] in (b'400', b'501'), answer[:200]
    assert not s.resets


def test_a_short_body_is_read_whole(served) -> None:
    s = served()
    answer = s.raw(reset_request(s.host, b'{"x": 1}') +
                   f'GET /api/status HTTP/1.1\r\nHost: {s.host}\r\nConnection: close\r\n\r\n'
                   .encode())
    assert answer.count(b'HTTP/1.1 200') == 2 and s.resets == [1]   # two real requests


# --- 8: the event rate --------------------------------------------------------------------

def read_events(port: int, host: str, seconds: float) -> list[tuple[float, dict]]:
    out = []
    req = urllib.request.Request(f'http://127.0.0.1:{port}/api/events', headers={'Host': host})
    with urllib.request.urlopen(req, timeout=5) as stream:
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            line = stream.readline().decode()
            if line.startswith('data: '):
                out.append((time.monotonic(), json.loads(line[6:])))
    return out


def test_at_most_30_events_a_second_under_a_flapping_state(served) -> None:
    """
    Carry at most 30 events a second under a flapping state.

    A status alternating OK/WARN at 200 Hz; then held WARN: the stream carries at most 30
    events per second (plus the first), and the held state arrives (never dropped).
    """
    s = served()
    running, hold = [True], [None]

    def flap() -> None:
        k = 0
        while running[0]:
            s.feed(hold[0] or ('OK' if k % 2 else 'WARN'))
            k += 1
            time.sleep(0.005)
    feeder = threading.Thread(target=flap, daemon=True)
    feeder.start()
    try:
        events = read_events(s.port, s.host, 2.0)
        states = {e['state'] for _, e in events}
        per_s = [sum(1 for t, _ in events if t0 <= t < t0 + 1.0) for t0 in
                 (events[0][0] + 0.001, events[0][0] + 0.5)]
        assert max(per_s) <= 30 + 1, per_s
        assert len(events) >= 10 and states >= {'OK', 'WARN'}, (len(events), states)
        hold[0] = 'STOP'
        time.sleep(0.05)
        s.state.on_stop(True)                       # a change of state after the flapping
        later = read_events(s.port, s.host, 0.5)
        assert later and all(e['state'] == 'STOP' for _, e in later[1:])
        assert later[-1][1]['state'] == 'STOP'
    finally:
        running[0] = False
        feeder.join(timeout=2)


# --- 9: event-stream cap, connection flood ------------------------------------------------

def open_stream(port: int, host: str) -> tuple[socket.socket, bytes]:
    sock = socket.create_connection(('127.0.0.1', port), timeout=5)
    sock.sendall(f'GET /api/events HTTP/1.1\r\nHost: {host}\r\n\r\n'.encode())
    return sock, sock.recv(4096)


def test_event_streams_beyond_the_cap_get_503_and_those_under_it_keep_getting_events(
        served) -> None:
    s = served(max_event_clients=4)
    running = [True]

    def feed() -> None:
        while running[0]:
            s.feed()
            time.sleep(0.01)
    threading.Thread(target=feed, daemon=True).start()
    socks = []
    try:
        answers = []
        for _ in range(10):
            sock, first = open_stream(s.port, s.host)
            socks.append(sock)
            answers.append(first)
        ok = [sock for sock, a in zip(socks, answers) if a.startswith(b'HTTP/1.1 200')]
        assert len(ok) == 4, [a[:12] for a in answers]
        assert sum(a.startswith(b'HTTP/1.1 503') for a in answers) == 6
        for sock in ok:                                    # each still gets events
            data = b''
            end = time.monotonic() + 3
            while data.count(b'data: ') < 5 and time.monotonic() < end:
                data += sock.recv(65536)
            assert data.count(b'data: ') >= 5
    finally:
        running[0] = False
        for sock in socks:
            sock.close()


FLOOD_CHILD = r"""
import resource, sys, threading, time
resource.setrlimit(resource.RLIMIT_NOFILE, (256, 256))
from pr_singularity_monitor.dashboard import server
from pr_singularity_monitor.dashboard.state import DashboardState
state = DashboardState(stale_after_s=0.5)
def feed():
    while True:
        state.on_status({'stop': False, 'level': 'OK', 'det_jd': 0.05, 'omega_deg': [10.0] * 6,
                         'omega_min_deg': 10.0, 'dominant_pair': '3-4', 'reason_text': 'NONE',
                         'stamp': time.time(), 'escape_q': [0.5] * 4})
        state.on_stop(False)
        time.sleep(0.01)
threading.Thread(target=feed, daemon=True).start()
backend = server.Backend(state, lambda: (False, 'no'), False, 'x' * 20, lambda: [],
                         lambda n: None, lambda m: None)
http = server.make_server('127.0.0.1', 0, backend)
server.serve_in_thread(http)
print(http.server_address[1], flush=True)
sys.stdin.read()                      # until the parent closes the pipe
"""


def test_a_connection_flood_under_a_low_fd_limit_leaves_the_operator_served(tmp_path) -> None:
    """
    Keep the operator served under a connection flood with a low fd limit.

    A server limited to 256 descriptors (in a subprocess), flooded with up to 2,000
    connections (idle or trickling a request) over at most 8 s from loopback: an open event
    stream keeps getting events and a normal client's GET is answered every time.
    """
    child = subprocess.Popen([sys.executable, '-c', FLOOD_CHILD], stdin=subprocess.PIPE,
                             stdout=subprocess.PIPE, env=os.environ.copy())
    flood: list[socket.socket] = []
    stop = threading.Event()
    try:
        port = int(child.stdout.readline())
        host = f'127.0.0.1:{port}'
        stream, first = open_stream(port, host)
        assert first.startswith(b'HTTP/1.1 200')
        stream.settimeout(2)
        opened = [0]

        def attack() -> None:
            end = time.monotonic() + 8.0
            while not stop.is_set() and opened[0] < 2000 and time.monotonic() < end:
                try:
                    sock = socket.create_connection(('127.0.0.1', port), timeout=1)
                except OSError:
                    continue
                opened[0] += 1
                if opened[0] % 2:                  # half trickle the start of a request
                    try:
                        sock.send(f'GET / HTTP/1.1\r\nHost: {host}\r\n'.encode())
                    except OSError:
                        pass
                flood.append(sock)
                if len(flood) > 600:
                    flood.pop(0).close()
        attacker = threading.Thread(target=attack, daemon=True)
        attacker.start()
        time.sleep(1.0)                             # the flood is under way
        served_ok = 0
        for _ in range(5):
            req = urllib.request.Request(f'http://127.0.0.1:{port}/api/status',
                                         headers={'Host': host})
            with urllib.request.urlopen(req, timeout=5) as r:
                served_ok += r.status == 200 and json.loads(r.read())['state'] == 'OK'
            time.sleep(0.2)
        events = b''
        end = time.monotonic() + 2.0
        while time.monotonic() < end:
            ready, _, _ = select.select([stream], [], [], 0.5)
            if ready:
                events += stream.recv(65536)
        assert served_ok == 5
        assert events.count(b'data: ') >= 5, events[-200:]
        assert opened[0] >= 300, opened[0]          # the flood really ran
        assert child.poll() is None                 # and the server is alive
        stop.set()
        attacker.join(timeout=10)
        stream.close()
    finally:
        stop.set()
        for sock in list(flood):
            sock.close()
        child.stdin.close()
        child.kill()
        child.wait(timeout=10)


# --- 12: symlinks in incident folders -----------------------------------------------------

def test_downloads_never_follow_symlinks(served, tmp_path) -> None:
    s = served()
    secret = tmp_path / 'secret_token'
    secret.write_text('the-secret\n')
    folder = s.root / 'incident_20261212T000000.000Z_DET_BELOW_LIMIT'
    folder.mkdir()
    (folder / 'metadata.yaml').write_text('ok: 1\n')
    (folder / 'data.mcap').write_bytes(b'\0' * 100)
    (folder / 'token').symlink_to(secret)
    (folder / 'passwd').symlink_to('/etc/passwd')
    (folder / 'sub').mkdir()
    (folder / 'sub' / 'x').write_text('x')
    os.mkfifo(folder / 'fifo')
    req = urllib.request.Request(f'http://127.0.0.1:{s.port}/api/incidents/{folder.name}.zip',
                                 headers={'Host': s.host})
    with urllib.request.urlopen(req, timeout=5) as r:
        path = tmp_path / 'got.zip'
        path.write_bytes(r.read())
    with zipfile.ZipFile(path) as archive:
        names = sorted(archive.namelist())
        assert names == [f'{folder.name}/data.mcap', f'{folder.name}/metadata.yaml'], names
        assert b'the-secret' not in b''.join(archive.read(n) for n in names)
        assert archive.read(f'{folder.name}/metadata.yaml') == b'ok: 1\n'


# --- 4 (pure): freshness from the stamp, every number blanked --------------------------------

def test_an_hour_old_status_is_never_ok_and_every_number_is_blanked() -> None:
    clock = [1000.0]
    node = [5000.0]
    st = DashboardState(stale_after_s=0.5, clock=lambda: clock[0], node_clock=lambda: node[0])
    st.on_diagnostics({'pose_rate_hz': '100.0', 'pose_sample_age_s': '0.004', 'other': 'x'})
    st.on_status(status(stamp=node[0] - 3600.0))
    st.on_stop(False)
    snap = st.snapshot(history=True)
    assert snap['state'] == 'NO DATA' and snap['stop'] is True and 'stamped' in \
        snap['reason_text']
    assert all(snap[k] is None for k in NUMBERS), {k: snap[k] for k in NUMBERS}
    assert snap['omega_deg'] == [None] * 6 and snap['escape_q'] == [None] * 4
    assert snap['inputs'] == {} and snap['way_out'] == ''
    st.on_status(status(stamp=node[0] + 3600.0))               # from the future: no better
    assert st.state() == 'NO DATA'
    st.on_status(status(stamp=node[0] - 0.01))                 # fresh: shown, inputs too
    snap = st.snapshot()
    assert snap['state'] == 'OK' and snap['age_s'] == pytest.approx(0.01, abs=1e-6)
    assert snap['inputs'] == {'pose_rate_hz': '100.0', 'pose_sample_age_s': '0.004'}
    clock[0] += 0.6                                            # received long ago
    assert st.snapshot()['state'] == 'NO DATA' and st.snapshot()['inputs'] == {}
    clock[0] -= 0.6
    st.on_stop_silent()                                        # the stop deadline missed
    assert st.snapshot()['state'] == 'NO DATA' and st.snapshot()['det_jd'] is None
    st.on_stop(False)
    assert st.state() == 'OK'
    clock[0] += 0.4                                            # diagnostics 3 s old: blanked
    node[0] += 0.4
    st.on_status(status(stamp=node[0]))
    clock[0] += 2.8
    node[0] += 2.8
    st.on_status(status(stamp=node[0]))
    assert st.state() == 'OK' and st.snapshot()['inputs'] == {}


def test_forged_diagnostics_are_bounded_text() -> None:
    st = DashboardState()
    st.on_diagnostics({f'k{i}_rate_hz' + 'x' * 200: 'v' * 500 for i in range(1000)})
    assert len(st.inputs) <= 32 and all(len(k) <= 80 and len(v) <= 80
                                        for k, v in st.inputs.items())


# --- 5: binding ---------------------------------------------------------------------------

@pytest.mark.parametrize('host', ['', '   ', 'not-an-address', '0.0.0.0.0', 'example.org',
                                  '127.0.0.1:8080'])
def test_an_empty_or_unparsable_host_is_refused(host) -> None:
    with pytest.raises(ValueError):
        server.parse_host(host)


def test_addresses_that_parse() -> None:
    assert server.parse_host('127.0.0.1') == '127.0.0.1'
    assert server.parse_host('localhost') == '127.0.0.1'
    assert server.parse_host('::1') == '::1' and server.host_name('::1') == '[::1]'
    assert server.is_loopback('127.0.0.2') and not server.is_loopback('0.0.0.0')


def test_allowed_hosts_and_ipv6_loopback(tmp_path) -> None:
    s = Served(tmp_path, allowed_hosts=['Robot.Clinic'])
    try:
        s.feed()
        code, _, _ = s.request('GET', '/api/status', {'Host': f'robot.clinic:{s.port}'})
        assert code == 200
        code, _, _ = s.request('GET', '/api/status', {'Host': f'other.clinic:{s.port}'})
        assert code == 421
    finally:
        s.close()
    try:
        socket.socket(socket.AF_INET6).close()
        v6 = server.make_server('::1', 0, server.Backend(
            DashboardState(), lambda: (False, ''), False, TOKEN, lambda: [], lambda n: None,
            lambda m: None))
    except OSError:
        pytest.skip('no IPv6 loopback on this host')
    try:
        server.serve_in_thread(v6)
        port = v6.server_address[1]
        req = urllib.request.Request(f'http://[::1]:{port}/api/status',
                                     headers={'Host': f'[::1]:{port}'})
        with urllib.request.urlopen(req, timeout=5) as r:
            assert json.loads(r.read())['state'] == 'NO DATA'
    finally:
        v6.stop()


@pytest.mark.parametrize('kind', ['line', 'headers', 'body'])
def test_requests_trickling_in_cannot_take_every_slot(served, kind) -> None:
    """
    Never let requests trickling in take every slot.

    Four slots, all held by clients that sent only part of a request (a request line, the
    headers without their end, or headers promising a body that never comes): a normal client
    is still answered, the oldest trickler being closed to make room.
    """
    s = served(max_connections=4)
    s.feed()
    partial = {'line': 'GET / HT',
               'headers': f'GET / HTTP/1.1\r\nHost: {s.host}\r\n',
               'body': f'POST /api/reset HTTP/1.1\r\nHost: {s.host}\r\nContent-Length: 100'
                       f'\r\nAuthorization: Bearer {TOKEN}\r\n\r\nab'}[kind]
    partial = [partial] * 4
    holders = []
    try:
        for data in partial:
            sock = socket.create_connection(('127.0.0.1', s.port), timeout=5)
            sock.sendall(data.encode())
            holders.append(sock)
        time.sleep(0.3)                                     # all four are being served
        for _ in range(3):
            code, _, body = s.request('GET', '/api/status')
            assert code == 200 and json.loads(body)['state'] == 'OK'
        assert not s.resets
    finally:
        for sock in holders:
            sock.close()


def test_two_sources_read_no_data() -> None:
    clock = [10.0]
    st = DashboardState(stale_after_s=0.5, clock=lambda: clock[0], node_clock=lambda: 1e9)
    st.on_status(status(stamp=1e9))
    st.on_stop(False)
    assert st.state() == 'OK'
    st.on_publishers('2 publishers of /singularity/stop')
    assert st.state() == 'NO DATA' and 'publishers' in st.snapshot()['reason_text']
    st.on_publishers('')
    assert st.state() == 'OK'
    st.on_interleaved('two writers', hold_s=1.0)
    assert st.state() == 'NO DATA'
    clock[0] += 0.4
    st.on_status(status(stamp=1e9))
    assert st.state() == 'NO DATA'                          # held for 1 s after the last sign
    clock[0] += 0.7
    st.on_status(status(stamp=1e9))
    assert st.state() == 'OK'
