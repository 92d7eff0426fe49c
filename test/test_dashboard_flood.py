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
The operator is served when other local clients take every event-stream or download slot.

Found by an independent attack on the dashboard: 16 event streams from any local process kept
the operator's page at NO DATA, and 64 slow readers of a large incident zip took every
connection. Now downloads have a cap of their own, and a page that gets no stream shows the
API's state by polling /api/status.
"""

from __future__ import annotations

import socket
import threading
import time

from pr_singularity_monitor.dashboard import server

from test_dashboard import chromium_driver
import test_dashboard_security
from test_dashboard_slowreaders import WATCH

served = test_dashboard_security.served

COUNT_RETRIES = """
const events = window.dashboardEvents;
if (events.__counted === undefined) {
  events.__counted = true;
  window.__retries = (window.__retries || 0) + 1;
}
return window.__retries - 1;
"""
"""Count the page's new EventSource objects (one per retry; each lives 1-2 s, looked at every
50 ms), the first one counted being the one already there."""
RETRIES_S = 60.0
"""Bound on how long three retries take on a saturated machine (idle: 3-6 s)."""


def slow_download(port: int, host: str, name: str) -> tuple[socket.socket, bytes]:
    """Start a download of name's zip with a tiny receive buffer and read none of it."""
    sock = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4096)
    sock.settimeout(5)
    sock.connect(('127.0.0.1', port))
    sock.sendall(f'GET /api/incidents/{name}.zip HTTP/1.1\r\nHost: {host}\r\n\r\n'.encode())
    return sock, sock.recv(64)


def test_slow_downloads_beyond_their_cap_get_503_and_the_status_is_served(served) -> None:
    s = served()
    s.feed()
    folder = s.root / 'incident_big'
    folder.mkdir()
    (folder / 'metadata.yaml').write_text('x: 1\n')
    (folder / 'data.bin').write_bytes(b'\0' * (8 << 20))     # far beyond the socket buffers
    socks = []
    try:
        answers = []
        for _ in range(server.MAX_DOWNLOADS + 3):
            sock, first = slow_download(s.port, s.host, 'incident_big')
            socks.append(sock)
            answers.append(first)
        assert sum(a.startswith(b'HTTP/1.1 200') for a in answers) == server.MAX_DOWNLOADS
        assert sum(a.startswith(b'HTTP/1.1 503') for a in answers) == 3
        for _ in range(5):
            code, _, _ = s.request('GET', '/api/status')
            assert code == 200
    finally:
        for sock in socks:
            sock.close()


def test_a_page_with_no_event_stream_free_shows_the_state_by_polling(served) -> None:
    from selenium.webdriver.common.by import By

    s = served(max_event_clients=0)                      # every stream refused (503)
    running = [True]

    def feed() -> None:
        while running[0]:
            s.feed('STOP')
            time.sleep(0.05)
    threading.Thread(target=feed, daemon=True).start()
    browser = chromium_driver()
    try:
        browser.get(f'http://{s.host}/')
        end = time.monotonic() + 10
        seen = set()
        while time.monotonic() < end:
            seen.add(browser.find_element(By.ID, 'state').text)
            if 'STOP' in seen:
                break
            time.sleep(0.1)
        assert 'STOP' in seen, seen
        assert 'polling' in browser.find_element(By.ID, 'connection').text
        assert 'OK' not in seen
        # each refused retry of the stream (every 1-2 s) leaves the polled state shown: no
        # "connection lost" while the polls are answered (a NO DATA from the silence rule on a
        # starved machine is fail-safe: not failed)
        browser.execute_script(WATCH)
        end = time.monotonic() + RETRIES_S
        while browser.execute_script(COUNT_RETRIES) < 3 and time.monotonic() < end:
            time.sleep(0.05)
        retries = browser.execute_script(COUNT_RETRIES)
        shown = browser.execute_script('return window.__seen')
        assert retries >= 3, f'{retries} refused retries seen in {RETRIES_S} s'
        assert 'connection:connection lost' not in shown, shown
        assert 'polling' in browser.find_element(By.ID, 'connection').text
        assert 'state:OK' not in shown, shown
        s.close()                                        # the polls go unanswered too
        end = time.monotonic() + RETRIES_S
        while (browser.find_element(By.ID, 'connection').text != 'connection lost' and
               time.monotonic() < end):
            time.sleep(0.05)
        assert browser.find_element(By.ID, 'connection').text == 'connection lost'
        assert browser.find_element(By.ID, 'state').text == 'NO DATA'
    finally:
        running[0] = False
        browser.quit()
