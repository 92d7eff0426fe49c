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
Readers that never read cannot hold the operator's slots (issue 31 item 2).

Found by an outside review: 64 connections with a 1 KB receive buffer, each sending 40
pipelined `GET /api/status?history` (answers of over 100 KB) and reading nothing, kept every
slot busy (busy connections were never evicted): the operator got 503 and an open page fell to
NO DATA. Here the same flood runs in a subprocess (reconnecting whenever the server closes one)
against a real server, while a real headless Chromium page keeps its event stream and shows a
change of state, and the operator's own requests are answered.
"""

from __future__ import annotations

import socket
import subprocess
import sys
import threading
import time

from pr_singularity_monitor.dashboard import server

from test_dashboard import chromium_driver
import test_dashboard_security

served = test_dashboard_security.served

ATTACK = r"""
import select, socket, sys, time
port, n, depth = int(sys.argv[1]), int(sys.argv[2]), int(sys.argv[3])
req = (f'GET /api/status?history HTTP/1.1\r\nHost: 127.0.0.1:{port}\r\n\r\n' * depth).encode()
poller, socks, made, closed = select.poll(), {}, 0, 0
GONE = select.POLLRDHUP | select.POLLHUP | select.POLLERR
def open_one():
    global made
    s = socket.socket()
    s.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 1024)
    s.setblocking(False)
    try:
        s.connect(('127.0.0.1', port))
    except BlockingIOError:
        pass
    socks[s.fileno()] = [s, False]
    poller.register(s, select.POLLOUT | GONE)
    made += 1
for _ in range(n):
    open_one()
poller.register(sys.stdin, select.POLLIN | select.POLLHUP)    # EOF: the test is done
print('flooding', flush=True)
end = time.monotonic() + 300                 # (a bound should the test never say)
while time.monotonic() < end:
    events = poller.poll(50)
    if any(fd == sys.stdin.fileno() for fd, _ in events):
        break
    for fd, ev in events:
        s, sent = socks[fd]
        if ev & GONE:                        # closed by the server: take the slot again
            poller.unregister(fd)
            del socks[fd]
            s.close()
            closed += 1
            open_one()
        elif ev & select.POLLOUT and not sent:
            try:
                s.send(req)                  # 40 requests at once; nothing is ever read
            except OSError:
                pass
            socks[fd][1] = True
            poller.modify(fd, GONE)
print(made, closed, flush=True)
"""
WATCH = """
window.__seen = [];
const watch = (id) => new MutationObserver(() => window.__seen.push(
  id + ':' + document.getElementById(id).textContent)).observe(
  document.getElementById(id), {childList: true, characterData: true, subtree: true});
watch('state');
watch('connection');
"""
SHOWN_S = 10.0
"""Bound on how late the page shows a change beside a saturated CPU (idle: ~0.1 s)."""
WAIT_S = 60.0
"""Bound on how long the flood takes to fill every slot on a saturated machine (idle: ~0.3 s)."""


def test_a_pipelined_slow_reader_flood_leaves_the_page_its_stream(served) -> None:
    from selenium.webdriver.common.by import By
    s = served()
    for _ in range(3000):                    # 30 s of history at 100 Hz: answers of ~150 KB
        s.feed('OK')
    code, _, body = s.request('GET', '/api/status?history')
    assert code == 200 and len(body) > 100_000, len(body)
    level = ['OK']
    running = [True]

    def feed() -> None:
        while running[0]:
            s.feed(level[0])
            time.sleep(0.05)
    threading.Thread(target=feed, daemon=True).start()
    browser = chromium_driver()
    attack = None
    try:
        browser.get(f'http://{s.host}/')
        text = lambda i: browser.find_element(By.ID, i).text  # noqa: E731

        def wait_text(element: str, want: str, timeout: float) -> None:
            end = time.monotonic() + timeout
            while (seen := text(element)) != want and time.monotonic() < end:
                time.sleep(0.05)
            assert seen == want, (element, seen)
        wait_text('state', 'OK', SHOWN_S)
        wait_text('connection', 'connected', SHOWN_S)
        browser.execute_script(WATCH)    # every state and connection line the page shows
        attack = subprocess.Popen(
            [sys.executable, '-c', ATTACK, str(s.port), str(server.MAX_CONNECTIONS), '40'],
            stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
        assert attack.stdout.readline().strip() == 'flooding'
        end = time.monotonic() + WAIT_S      # the flood holds every slot and is evicted
        while time.monotonic() < end and not (
                len(s.http.conns) >= server.MAX_CONNECTIONS and s.http.evictions > 0):
            time.sleep(0.05)
        assert len(s.http.conns) >= server.MAX_CONNECTIONS - 1 and s.http.evictions > 0, \
            (len(s.http.conns), s.http.evictions)
        codes, waits = [], []
        for _ in range(10):                  # the operator's own requests are answered
            start = time.monotonic()
            code, _, _ = s.request('GET', '/api/status')
            waits.append(time.monotonic() - start)
            codes.append(code)
        level[0] = 'STOP'                    # a change of state reaches the page's stream
        changed = time.monotonic()
        wait_text('state', 'STOP', SHOWN_S)
        shown = time.monotonic() - changed
        flooded = attack.poll() is None      # all of the above happened under the flood
        out, _ = attack.communicate(timeout=WAIT_S)    # (stdin closed: it stops)
        made, closed = (int(v) for v in out.split())
        seen = browser.execute_script('return window.__seen')
        print(f'flood: {made} connections made, {closed} closed by the server; evictions '
              f'{s.http.evictions}, write deadlines {s.http.deadlines}, 503s {s.http.refused}; '
              f'operator GETs {codes}, slowest {max(waits):.3f} s; STOP shown {shown:.3f} s '
              'after the change')
        assert flooded, 'the flood ended before the checks'
        assert codes == [200] * 10, codes
        assert closed > 0, closed                         # it saw its connections closed
        # its stream was never lost (no 'connection lost', no polling) and it never showed OK
        # once the state was STOP; NO DATA moments (the feeding thread or the browser starved
        # on a saturated machine) are fail-safe and counted, not failed
        lost = [e for e in seen if e.startswith('connection:') and e != 'connection:connected']
        assert not lost, lost
        states = [e for e in seen if e.startswith('state:')]
        assert 'state:OK' not in states[states.index('state:STOP'):], states
        print(f"NO DATA shown {states.count('state:NO DATA')} times during the flood")
        assert text('connection') == 'connected'          # its stream was never lost
    finally:
        running[0] = False
        if attack is not None and attack.poll() is None:
            attack.kill()
            attack.wait(timeout=10)
        browser.quit()


def test_a_reader_that_stops_reading_is_closed_at_its_write_deadline(served) -> None:
    """One slow reader, no competition: its answer's deadline closes it (no eviction)."""
    s = served()
    for _ in range(3000):
        s.feed('OK')
    sock = socket.socket()
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 1024)
    sock.settimeout(5)
    sock.connect(('127.0.0.1', s.port))
    try:
        sock.sendall(f'GET /api/status?history HTTP/1.1\r\nHost: {s.host}\r\n\r\n'.encode())
        start = time.monotonic()
        end = start + server.WRITE_DEADLINE_S + 30
        while not s.http.conns and time.monotonic() < end:     # accepted ...
            time.sleep(0.01)
        assert s.http.conns
        while s.http.conns and time.monotonic() < end:         # ... and closed
            time.sleep(0.05)
        took = time.monotonic() - start
        assert not s.http.conns and s.http.deadlines == 1, (s.http.conns, s.http.deadlines)
        assert took >= server.WRITE_DEADLINE_S - 0.5, took
    finally:
        sock.close()


def test_pipelined_requests_are_all_answered_in_order(served) -> None:
    """Served one at a time (each answer received before the next is read), none lost."""
    s = served()
    s.feed()
    one = f'GET /api/status HTTP/1.1\r\nHost: {s.host}\r\n\r\n'
    answer = s.raw((one * 3 + f'GET /nope HTTP/1.1\r\nHost: {s.host}\r\nConnection: close'
                    '\r\n\r\n').encode())
    starts = [i for i in range(len(answer)) if answer.startswith(b'HTTP/1.1 ', i)]
    codes = [answer[i + 9:i + 12] for i in starts]
    assert codes == [b'200', b'200', b'200', b'404'], codes


def test_the_history_bucket_allows_its_rate_and_no_more() -> None:
    t = [0.0]
    bucket = server.TokenBucket(8.0, 8.0, clock=lambda: t[0])
    assert sum(bucket.take() for _ in range(20)) == 8            # the burst
    t[0] += 0.5
    assert sum(bucket.take() for _ in range(20)) == 4            # 8 a second
    t[0] += 100.0
    assert sum(bucket.take() for _ in range(20)) == 8            # never more than the burst
    t[0] -= 50.0                                                 # a clock going back: no credit
    assert not bucket.take()


def test_history_requests_beyond_the_bucket_get_503(served) -> None:
    s = served()
    s.feed()
    s.http.history_bucket = server.TokenBucket(4.0, 4.0, clock=lambda: 0.0)   # time stands
    codes = [s.request('GET', '/api/status?history')[0] for _ in range(6)]
    assert codes == [200] * 4 + [503] * 2, codes
    assert s.request('GET', '/api/status')[0] == 200              # the plain status is served


def test_a_client_that_reads_nothing_has_one_answer_queued_not_forty(served) -> None:
    """Pipelining one at a time: 40 small requests, nothing read, at most ~1 answer queued."""
    s = served()
    s.feed()
    size = len(s.request('GET', '/api/status')[2]) + 400          # an answer with its headers
    end = time.monotonic() + 30          # that request's connection, closed by the server
    while s.http.conns and time.monotonic() < end:
        time.sleep(0.01)
    assert not s.http.conns, "the first request's connection was never closed"
    sock = socket.socket()
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 1024)
    sock.settimeout(5)
    sock.connect(('127.0.0.1', s.port))
    try:
        sock.sendall(f'GET /api/status HTTP/1.1\r\nHost: {s.host}\r\n\r\n'.encode() * 40)
        end = time.monotonic() + 30
        while time.monotonic() < end and not any(        # the server waits for it to read
                c.mode == server.STALLED for c in list(s.http.conns.values())):
            time.sleep(0.01)
        conns = list(s.http.conns)
        assert len(conns) == 1 and s.http.conns[conns[0]].mode == server.STALLED
        queued = server.send_queue_bytes(conns[0])
        print(f'queued {queued} bytes; one answer is ~{size}; 40 would be ~{40 * size}')
        assert 0 < queued <= 2 * size, (queued, size)
    finally:
        sock.close()
