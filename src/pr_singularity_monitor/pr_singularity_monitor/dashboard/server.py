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
The dashboard's HTTP server, on the standard library (http.server, threads). No ROS.

It serves one page with its assets, JSON status, server-sent events, the guarded reset,
incident downloads.

Why the standard library: the page needs one GET per asset, one JSON endpoint, one event
stream and one POST; http.server's ThreadingHTTPServer serves that with no dependency to pin,
audit or keep alive in a clinic that runs offline. Server-sent events rather than WebSocket:
one-way push is all the page needs, and browsers reconnect by themselves.

Holding its ground: every connection has a socket timeout; at most MAX_CONNECTIONS are served
at once (one thread each) and at most MAX_EVENT_CLIENTS of them are event streams. A
connection holds its slot only while it keeps up: one only waiting for (or trickling in) a
request, or one whose answer has made no progress for STALL_GRACE_S (its reader does not read),
is closed when a new connection needs the slot (idle ones first, then the longest stalled), so
neither a flood of idle connections nor one of readers that never read can lock the operator
out. Every answer is written against a deadline (WRITE_DEADLINE_S; a reader that does not take
it in time is closed), at most SEND_BUFFER_BYTES of it wait in the kernel, and pipelined
requests are served one at a time: the next one is read only once the previous answer has been
received (the send queue empty), within the same deadline. Beyond the cap a connection that
finds nothing to evict within EVICT_WAIT_S gets a 503.
"""

from __future__ import annotations

import errno
import fcntl
import http.server
import ipaddress
import json
import os
import pathlib
import re
import select
import socket
import stat
import struct
import termios
import threading
import time
import typing
import zipfile

from . import auth
from .state import DashboardState

STATIC = pathlib.Path(__file__).resolve().parent / 'static'
TYPES = {'.html': 'text/html; charset=utf-8', '.js': 'text/javascript; charset=utf-8',
         '.css': 'text/css; charset=utf-8', '.svg': 'image/svg+xml', '.png': 'image/png'}
MAX_PUSH_HZ = 30.0
HEARTBEAT_S = 0.25
INCIDENT_NAME = re.compile(r'^incident_[A-Za-z0-9_.-]+$')
MAX_BODY_BYTES = 4096
"""A reset POST carries no body; anything longer is refused (413) and the connection closed."""
SOCKET_TIMEOUT_S = 10.0
"""Per connection: a read or write that makes no progress for this long closes it."""
MAX_CONNECTIONS = 64
MAX_EVENT_CLIENTS = 16
MAX_DOWNLOADS = 4
"""Incident downloads at once: a slow reader of a large zip holds its connection (it makes
progress, so no timeout fires); beyond this a download gets 503, and the other slots stay free
for the operator's status and events."""
LISTEN_BACKLOG = 128
"""The listen queue: twice the connection cap, so that a burst waits instead of being reset."""
EVICT_WAIT_S = 0.5
WRITE_DEADLINE_S = 5.0
"""Per answer (per event of a stream, per 64 KiB of a download): a reader that has not taken
it in this long is closed."""
STALL_GRACE_S = 0.25
"""An answer that made no progress for this long marks its connection stalled: evictable when a
new connection needs the slot. A reader that keeps up is never stalled (on loopback its kernel
takes each answer within milliseconds)."""
SEND_BUFFER_BYTES = 64 * 1024
"""SO_SNDBUF of every connection (Linux doubles it): the bound on an answer's bytes queued in
the kernel for a reader that does not read."""
WRITE_CHUNK = 64 * 1024
HISTORY_PER_S = 8.0
"""Answers with the 30 s history (~150 KB of JSON, milliseconds of CPU under the interpreter
lock each) at most this many a second, all clients together (a burst of as many): a flood of
them would starve the node's own threads (the data would read NO DATA). Beyond it
/api/status?history gets 503 and an event stream's first event comes without the history."""


LOOPBACK_NAMES = ('127.0.0.1', 'localhost', '[::1]')
CSP = ("default-src 'self'; script-src 'self'; style-src 'self'; img-src 'self'; "
       "connect-src 'self'; object-src 'none'; base-uri 'none'; form-action 'none'; "
       "frame-ancestors 'none'")
SECURITY_HEADERS = (('Content-Security-Policy', CSP), ('X-Content-Type-Options', 'nosniff'),
                    ('X-Frame-Options', 'DENY'), ('Referrer-Policy', 'no-referrer'),
                    ('Cross-Origin-Opener-Policy', 'same-origin'),
                    ('Cross-Origin-Resource-Policy', 'same-origin'))
SERVER_NAME = 'pr-singularity-dashboard'


class TokenBucket:
    """At most rate events a second, bursts of burst; the clock is injected for tests."""

    def __init__(self, rate: float, burst: float,
                 clock: typing.Callable[[], float] = time.monotonic) -> None:
        self.rate, self.burst, self.clock = rate, burst, clock
        self.tokens, self.at = burst, clock()
        self.lock = threading.Lock()

    def take(self) -> bool:
        """One token if there is one (True), else False."""
        with self.lock:
            now = self.clock()
            self.tokens = min(self.burst, self.tokens + max(0.0, now - self.at) * self.rate)
            self.at = now
            if self.tokens >= 1.0:
                self.tokens -= 1.0
                return True
            return False


class Backend(typing.NamedTuple):
    """What the server needs from the node: the state, the reset call and the incidents."""

    state: DashboardState
    reset: typing.Callable[[], tuple[bool, str]]          # calls /singularity/reset
    allow_reset: bool
    token: str
    incidents: typing.Callable[[], list[dict[str, typing.Any]]]
    incident_path: typing.Callable[[str], pathlib.Path | None]
    log: typing.Callable[[str], None]


def parse_host(host: str) -> str:
    """Return the bind address, checked: an IP literal or localhost; ValueError otherwise."""
    host = host.strip()
    if host == 'localhost':
        return '127.0.0.1'
    if not host:
        raise ValueError('host is empty (give 127.0.0.1, or an address to expose the page on)')
    try:
        return str(ipaddress.ip_address(host.strip('[]')))
    except ValueError:
        raise ValueError(f'host {host!r} is not an IP address') from None


def is_loopback(host: str) -> bool:
    return ipaddress.ip_address(host).is_loopback


def host_name(host: str) -> str:
    """Return the address as it appears in a URL and a Host header ([::1] for IPv6)."""
    return f'[{host}]' if ':' in host else host


IDLE, BUSY, STALLED = 'idle', 'busy', 'stalled'


class _Conn:
    """What the server knows of one connection: idle, busy or stalled since when."""

    __slots__ = ('mode', 'since', 'events')

    def __init__(self, now: float) -> None:
        self.mode, self.since, self.events = IDLE, now, False


class DashboardServer(http.server.ThreadingHTTPServer):
    """ThreadingHTTPServer with a connection cap, eviction of idle or stalled connections."""

    daemon_threads = True
    request_queue_size = LISTEN_BACKLOG

    def __init__(self, host: str, port: int, handler: type,
                 allowed_hosts: typing.Iterable[str] = (),
                 max_connections: int = MAX_CONNECTIONS,
                 max_event_clients: int = MAX_EVENT_CLIENTS) -> None:
        self.address_family = socket.AF_INET6 if ':' in host else socket.AF_INET
        self.slots = threading.BoundedSemaphore(max_connections)
        self.event_slots = threading.BoundedSemaphore(max_event_clients)
        self.download_slots = threading.BoundedSemaphore(MAX_DOWNLOADS)
        self.conns: dict[socket.socket, _Conn] = {}
        self.evicted: set[socket.socket] = set()
        self.conns_lock = threading.Lock()
        self.closing = False
        self.refused = 0
        self.history_bucket = TokenBucket(HISTORY_PER_S, HISTORY_PER_S)
        self.evictions = 0                   # connections closed to make room (idle, stalled)
        self.deadlines = 0                   # connections closed at their write deadline
        super().__init__((host, port), handler)
        names = {*LOOPBACK_NAMES, host_name(host), *(h.strip().lower() for h in allowed_hosts)}
        self.allowed_names = frozenset(n for n in names if n)

    # --- Host allow-list (DNS rebinding) ------------------------------------------------

    def host_allowed(self, header: str | None) -> bool:
        """Host is a loopback name, the bound address or an allowed name, with our port."""
        if not header:
            return False
        header = header.strip().lower()
        if header.startswith('['):
            name, _, rest = header.partition(']')
            name, port = name + ']', rest[1:] if rest.startswith(':') else None
            if rest and port is None:
                return False
        else:
            name, sep, port = header.partition(':')
            port = port if sep else None
        expected = str(self.server_address[1])
        return name in self.allowed_names and (port == expected or (port is None and
                                                                    expected == '80'))

    # --- connection cap -----------------------------------------------------------------

    def get_request(self) -> tuple[socket.socket, typing.Any]:
        try:
            return super().get_request()
        except OSError as err:
            if err.errno in (errno.EMFILE, errno.ENFILE, errno.ENOBUFS, errno.ENOMEM):
                self.evict()                 # out of descriptors: free one, do not spin
                time.sleep(0.02)
            raise

    def _take_slot(self) -> bool:
        """Take a free slot, or one freed by evicting an idle or stalled one (EVICT_WAIT_S)."""
        if self.slots.acquire(blocking=False):
            return True
        end = time.monotonic() + EVICT_WAIT_S
        while not self.closing:
            left = end - time.monotonic()
            if left <= 0:
                return False
            wait = min(left, 0.1) if self.evict() else min(left, 0.02)
            if self.slots.acquire(timeout=wait):
                return True
        return False

    def process_request(self, request: socket.socket, client_address: typing.Any) -> None:
        if self.closing or not self._take_slot():
            self.refused += 1
            self._refuse(request)
            return
        try:
            request.setsockopt(socket.SOL_SOCKET, socket.SO_SNDBUF, SEND_BUFFER_BYTES)
        except OSError:
            pass
        with self.conns_lock:
            self.conns[request] = _Conn(time.monotonic())
        try:
            super().process_request(request, client_address)
        except RuntimeError:                 # no thread could be started
            self._forget(request)
            self._refuse(request)

    def process_request_thread(self, request: socket.socket, client_address: typing.Any) -> None:
        try:
            super().process_request_thread(request, client_address)
        finally:
            self._forget(request)

    def _forget(self, request: socket.socket) -> None:
        with self.conns_lock:
            known = self.conns.pop(request, None) is not None
            self.evicted.discard(request)
        if known:
            self.slots.release()

    def _refuse(self, request: socket.socket) -> None:
        """503 without a thread: one non-blocking send, then close."""
        try:
            request.setblocking(False)
            request.send(b'HTTP/1.1 503 Service Unavailable\r\nRetry-After: 1\r\n'
                         b'Content-Length: 0\r\nConnection: close\r\n\r\n')
        except OSError:
            pass
        self.shutdown_request(request)

    def set_mode(self, request: socket.socket, mode: str, events: bool | None = None) -> bool:
        """Mark a connection idle, busy or stalled (since now); False if it was evicted."""
        with self.conns_lock:
            conn = self.conns.get(request)
            if conn is None or request in self.evicted:
                return False
            if conn.mode != mode:
                conn.mode, conn.since = mode, time.monotonic()
            if events is not None:
                conn.events = events
            return True

    def set_idle(self, request: socket.socket, idle: bool) -> bool:
        """Mark a connection idle (waiting for a request) or busy; False if it was evicted."""
        return self.set_mode(request, IDLE if idle else BUSY)

    def evict(self, events_only: bool = False) -> bool:
        """
        Close one connection that does not keep up, to make room; False when there is none.

        The one waiting longest of those idle (waiting for or trickling in a request) or
        stalled (its answer made no progress) for at least STALL_GRACE_S: a new connection has
        that long to send its request. A busy connection whose answer progresses is never
        closed; events_only: only a stalled event stream.
        """
        now = time.monotonic()
        with self.conns_lock:
            pool = [(c.since, s, c.mode) for s, c in self.conns.items()
                    if now - c.since >= STALL_GRACE_S and (
                        (c.mode == STALLED and (c.events or not events_only)) or
                        (c.mode == IDLE and not events_only))]
            if not pool:
                return False
            _, victim, mode = min(pool, key=lambda item: item[0])
            self.conns[victim].mode = BUSY   # no longer a candidate
            self.evicted.add(victim)
            self.evictions += 1
        if mode == STALLED:
            _abort_on_close(victim)          # its unread answer is dropped, not kept queued
        _shutdown(victim)
        return True

    def handle_error(self, request: typing.Any, client_address: typing.Any) -> None:
        pass                                 # a client gone mid-answer is no server error

    def stop(self) -> None:
        """Stop serving: the accept loop, the listening socket, every open connection."""
        self.closing = True
        self.shutdown()
        self.server_close()
        with self.conns_lock:
            open_conns = list(self.conns)
        for sock in open_conns:
            _shutdown(sock)


def send_queue_bytes(sock: socket.socket) -> int:
    """Return the bytes sent on sock not yet acknowledged by its peer (SIOCOUTQ); 0 if unknown."""
    try:
        raw = fcntl.ioctl(sock.fileno(), termios.TIOCOUTQ, b'\0\0\0\0')
    except (OSError, ValueError):
        return 0
    return struct.unpack('i', raw)[0]


class DeadlineWriter:
    """
    The handler's wfile: every write done within WRITE_DEADLINE_S, or the connection closed.

    While a write makes no progress the connection is marked stalled (evictable after
    STALL_GRACE_S); each piece the kernel takes marks it busy again.
    """

    def __init__(self, sock: socket.socket, server: DashboardServer) -> None:
        self.sock, self.server = sock, server
        self.closed = False

    def write(self, data: bytes) -> int:
        view = memoryview(data)
        total = len(view)
        while view:
            self._send(view[:WRITE_CHUNK])
            view = view[WRITE_CHUNK:]
        return total

    def _send(self, view: memoryview) -> None:
        deadline = time.monotonic() + WRITE_DEADLINE_S
        poller = select.poll()
        poller.register(self.sock, select.POLLOUT)
        while view:
            left = deadline - time.monotonic()
            if left <= 0 or self.server.closing:
                self._deadline()
            if not poller.poll(0):           # the kernel holds SEND_BUFFER_BYTES: stalled
                if not self.server.set_mode(self.sock, STALLED):
                    raise ConnectionAbortedError('evicted: the reader did not keep up')
                poller.poll(max(1, int(min(left, 0.05) * 1000)))
                continue
            try:
                sent = self.sock.send(view, socket.MSG_DONTWAIT)
            except BlockingIOError:
                self.server.set_mode(self.sock, STALLED)
                time.sleep(0.001)
                continue
            view = view[sent:]
            if not self.server.set_mode(self.sock, BUSY):
                raise ConnectionAbortedError('evicted: the reader did not keep up')

    def drain(self) -> None:
        """Wait until the peer has received everything written (pipelining: one at a time)."""
        deadline = time.monotonic() + WRITE_DEADLINE_S
        pause = 0.001
        while send_queue_bytes(self.sock) > 0:
            if time.monotonic() > deadline or self.server.closing:
                self._deadline()
            if not self.server.set_mode(self.sock, STALLED):
                raise ConnectionAbortedError('evicted: the reader did not keep up')
            time.sleep(pause)
            pause = min(pause * 2, 0.02)

    def _deadline(self) -> typing.NoReturn:
        with self.server.conns_lock:
            self.server.deadlines += 1
        _abort_on_close(self.sock)
        raise TimeoutError(f'the reader took nothing for {WRITE_DEADLINE_S} s')

    def flush(self) -> None:
        pass                                 # unbuffered: every write went out (or raised)

    def close(self) -> None:
        self.closed = True


def _abort_on_close(sock: socket.socket) -> None:
    """
    Reset, not a graceful close, when sock is closed (SO_LINGER 0).

    A FIN would wait behind the unread answer (kernel buffers held for minutes, the peer never
    told).
    """
    try:
        sock.setsockopt(socket.SOL_SOCKET, socket.SO_LINGER, struct.pack('ii', 1, 0))
    except OSError:
        pass


def _shutdown(sock: socket.socket) -> None:
    try:
        sock.shutdown(socket.SHUT_RDWR)
    except OSError:
        pass


def make_server(host: str, port: int, backend: Backend, allowed_hosts: typing.Iterable[str] = (),
                max_connections: int = MAX_CONNECTIONS,
                max_event_clients: int = MAX_EVENT_CLIENTS) -> DashboardServer:
    """Return the server bound to host:port (host checked by parse_host; ValueError when bad)."""
    handler = type('Handler', (_Handler,), {'backend': backend})
    return DashboardServer(parse_host(host), port, handler, allowed_hosts, max_connections,
                           max_event_clients)


class _Handler(http.server.BaseHTTPRequestHandler):
    backend: Backend
    server: DashboardServer
    protocol_version = 'HTTP/1.1'
    default_request_version = 'HTTP/1.0'     # no header-less HTTP/0.9 answers (no CSP)
    server_version = SERVER_NAME
    timeout = SOCKET_TIMEOUT_S

    def version_string(self) -> str:
        return SERVER_NAME                   # no Python version

    def log_message(self, format: str, *args: typing.Any) -> None:  # noqa: A002 (stdlib API)
        pass                                 # requests are not logged (30 Hz events)

    def end_headers(self) -> None:
        for name, value in SECURITY_HEADERS:
            self.send_header(name, value)
        super().end_headers()

    def setup(self) -> None:
        super().setup()
        self.wfile = DeadlineWriter(self.connection, self.server)   # type: ignore[assignment]
        self.answered = False

    def handle_one_request(self) -> None:
        try:
            if self.answered:                # pipelined or kept alive: one answer at a time
                self.wfile.drain()
        except OSError:
            self.close_connection = True
            return
        if not self.server.set_idle(self.connection, True):
            self.close_connection = True
            return
        self.answered = True
        super().handle_one_request()

    def _begin(self) -> bool:
        """
        Begin every request: Host allowed, body read whole, then busy; False = answered or gone.

        Busy: no longer evictable (a request still trickling in can be closed to make room).
        """
        if len(self.headers.get_all('Host') or []) > 1:     # RFC 9112 3.2: 400
            self._json(400, {'error': 'more than one Host header'}, close=True)
            return False
        if not self.server.host_allowed(self.headers.get('Host')):
            self._json(421, {'error': 'this server does not answer for that Host'}, close=True)
            return False
        if self.headers.get('Transfer-Encoding') is not None:
            self._json(501, {'error': 'Transfer-Encoding is not supported'}, close=True)
            return False
        raw = self.headers.get('Content-Length')
        if len(self.headers.get_all('Content-Length') or []) > 1:
            self._json(400, {'success': False, 'message': 'more than one Content-Length'},
                       close=True)
            return False
        try:
            length = int(raw or 0)
            if length < 0 or not (raw or '0').strip().isdigit():
                raise ValueError(raw)
        except ValueError:
            self._json(400, {'success': False, 'message': 'bad Content-Length'}, close=True)
            return False
        if length > MAX_BODY_BYTES:
            self._json(413, {'success': False, 'message': f'a body over {MAX_BODY_BYTES} bytes '
                             'is refused'}, close=True)
            return False
        if length and len(self.rfile.read(length)) < length:
            self.close_connection = True     # the client left mid-body (or was evicted)
            return False
        if not self.server.set_idle(self.connection, False):
            self.close_connection = True     # evicted while its request trickled in
            return False
        return True

    # --- GET ---------------------------------------------------------------------------

    def do_GET(self) -> None:  # noqa: N802 (stdlib API)
        if not self._begin():
            return
        path, _, query = self.path.partition('?')
        if path in ('/', '/index.html'):
            self._file(STATIC / 'index.html')
        elif path.startswith('/static/'):
            name = path[len('/static/'):]
            files = {p.name: p for p in STATIC.iterdir() if p.is_file()}
            if name in files:
                self._file(files[name])
            else:
                self._json(404, {'error': 'not found'})
        elif path == '/api/status':
            if 'history' in query and not self.server.history_bucket.take():
                self._json(503, {'error': 'too many history requests; retry'}, retry_after=1)
            else:
                self._json(200, self.backend.state.snapshot(history='history' in query))
        elif path == '/api/events':
            self._events()
        elif path == '/api/incidents':
            self._json(200, {'incidents': self.backend.incidents()})
        elif path.startswith('/api/incidents/'):
            self._incident(path[len('/api/incidents/'):])
        else:
            self._json(404, {'error': 'not found'})

    def _file(self, path: pathlib.Path) -> None:
        body = path.read_bytes()
        self.send_response(200)
        self.send_header('Content-Type', TYPES.get(path.suffix, 'application/octet-stream'))
        self.send_header('Content-Length', str(len(body)))
        self.send_header('Cache-Control', 'no-cache')
        self.end_headers()
        self.wfile.write(body)

    def _json(self, code: int, payload: typing.Any, close: bool = False,
              retry_after: int | None = None) -> None:
        body = json.dumps(payload, allow_nan=False).encode()
        self.send_response(code)
        self.send_header('Content-Type', 'application/json')
        self.send_header('Content-Length', str(len(body)))
        self.send_header('Cache-Control', 'no-store')
        if retry_after is not None:
            self.send_header('Retry-After', str(retry_after))
        if close:
            self.send_header('Connection', 'close')
            self.close_connection = True
        self.end_headers()
        self.wfile.write(body)

    def _events(self) -> None:
        """
        Serve server-sent events: at most MAX_PUSH_HZ a second, at least every HEARTBEAT_S.

        At most MAX_PUSH_HZ a second whatever the state does (a change arriving between two
        slots goes out at the next one, with the newest snapshot), and at least every
        HEARTBEAT_S (so that silence shows as NO DATA within that).
        """
        if not (self.server.event_slots.acquire(blocking=False) or (
                self.server.evict(events_only=True) and
                self.server.event_slots.acquire(timeout=EVICT_WAIT_S))):
            self._json(503, {'error': 'too many event-stream clients'}, close=True, retry_after=1)
            return
        self.server.set_mode(self.connection, BUSY, events=True)
        try:
            self.send_response(200)
            self.send_header('Content-Type', 'text/event-stream')
            self.send_header('Cache-Control', 'no-store')
            self.send_header('Connection', 'close')
            self.end_headers()
            self.close_connection = True
            self._push(self.backend.state)
        except OSError:
            return                           # the client left (or stopped reading)
        finally:
            self.server.event_slots.release()

    def _push(self, state: DashboardState) -> None:
        version, last, first = -1, -1.0, True
        slot = 1.0 / MAX_PUSH_HZ
        while not self.server.closing:
            version = state.wait(version, HEARTBEAT_S)
            pause = last + slot - time.monotonic()
            if pause > 0:
                time.sleep(pause)
            snap = state.snapshot(history=first and self.server.history_bucket.take())
            first = False
            self.wfile.write(f'data: {json.dumps(snap, allow_nan=False)}\n\n'.encode())
            self.wfile.flush()
            last = time.monotonic()

    def _incident(self, name: str) -> None:
        name = name.removesuffix('.zip')
        path = self.backend.incident_path(name) if INCIDENT_NAME.match(name) else None
        if path is None:
            self._json(404, {'error': 'no such incident'})
            return
        if not self.server.download_slots.acquire(blocking=False):
            self._json(503, {'error': 'too many downloads at once'}, close=True, retry_after=1)
            return
        try:
            self._zip(name, path)
        finally:
            self.server.download_slots.release()

    def _zip(self, name: str, path: pathlib.Path) -> None:
        """Stream the incident folder as a zip of its regular files (never through a link)."""
        self.send_response(200)
        self.send_header('Content-Type', 'application/zip')
        self.send_header('Content-Disposition', f'attachment; filename="{name}.zip"')
        self.send_header('Connection', 'close')
        self.end_headers()
        self.close_connection = True
        with zipfile.ZipFile(_Unseekable(self.wfile), 'w', zipfile.ZIP_STORED) as zf:
            for entry_name, fd, info in regular_files(path):
                with os.fdopen(fd, 'rb') as src:
                    zinfo = zipfile.ZipInfo(f'{name}/{entry_name}',
                                            time.gmtime(info.st_mtime)[:6])
                    zinfo.file_size = info.st_size
                    with zf.open(zinfo, 'w', force_zip64=info.st_size > 2**31) as dst:
                        while chunk := src.read(1 << 20):
                            dst.write(chunk)

    # --- POST --------------------------------------------------------------------------

    def do_POST(self) -> None:  # noqa: N802 (stdlib API)
        if not self._begin():
            return
        path = self.path.split('?', 1)[0]
        if path not in ('/api/reset', '/api/recorder/ack'):
            self._json(404, {'error': 'not found'})
            return
        b = self.backend
        if not self._same_origin():
            b.log(f'dashboard reset refused: a cross-origin request (Origin '
                  f'{self.headers.get("Origin")!r:.80}, from {self.client_address[0]})')
            self._json(403, {'success': False, 'message': 'cross-origin requests are refused'},
                       close=True)
            return
        if not b.allow_reset and path == '/api/reset':
            self._json(403, {'success': False, 'message': 'reset from the dashboard is disabled '
                             '(parameter allow_reset)'})
            return
        if not auth.authorized(self.headers.get('Authorization'), b.token):
            b.log(f'dashboard {path} refused: no or wrong token (from {self.client_address[0]})')
            body = json.dumps({'success': False, 'message': 'a valid token is needed'}).encode()
            self.send_response(401)
            self.send_header('WWW-Authenticate', 'Bearer realm="pr-singularity-monitor"')
            self.send_header('Content-Type', 'application/json')
            self.send_header('Content-Length', str(len(body)))
            self.end_headers()
            self.wfile.write(body)
            return
        if path == '/api/recorder/ack':
            had = b.state.ack_recorder()
            message = ("the incident recorder's alarm acknowledged" if had else
                       'the incident recorder had no alarm')
            b.log(f'dashboard: {message} (from {self.client_address[0]})')
            self._json(200, {'success': True, 'message': message})
            return
        success, message = b.reset()
        b.log(f'dashboard reset from {self.client_address[0]}: {message}')
        self._json(200, {'success': success, 'message': message})

    def _same_origin(self) -> bool:
        """Origin, when sent, is this page's own; a browser's Sec-Fetch-Site agrees."""
        origin = self.headers.get('Origin')
        host = (self.headers.get('Host') or '').strip().lower()
        if origin is not None and origin.strip().lower() not in (f'http://{host}',
                                                                 f'https://{host}'):
            return False
        site = self.headers.get('Sec-Fetch-Site')
        return site is None or site.strip().lower() in ('same-origin', 'none')


def regular_files(folder: pathlib.Path) -> typing.Iterator[tuple[str, int, os.stat_result]]:
    """
    Yield (name, open fd, stat) of each regular file directly in folder, sorted.

    It never follows a symlink (lstat, then O_NOFOLLOW and an fstat that must agree) and skips
    a file with more than one hard link (st_nlink > 1): a link planted in an incident folder
    cannot pull another file (the token, say) into a download. The recorder writes each file
    once, with one link.
    """
    with os.scandir(folder) as it:
        names = sorted(e.name for e in it)
    for entry_name in names:
        full = os.path.join(folder, entry_name)
        try:
            before = os.lstat(full)
            if not stat.S_ISREG(before.st_mode):
                continue
            fd = os.open(full, os.O_RDONLY | os.O_NOFOLLOW | os.O_NONBLOCK)
        except OSError:
            continue
        info = os.fstat(fd)
        if not stat.S_ISREG(info.st_mode) or info.st_nlink != 1 or \
                (info.st_dev, info.st_ino) != (before.st_dev, before.st_ino):
            os.close(fd)
            continue
        yield entry_name, fd, info


class _Unseekable:
    """A write-only stream for zipfile (which then writes data descriptors, no seeks)."""

    def __init__(self, raw: typing.BinaryIO) -> None:
        self.raw = raw
        self.written = 0

    def write(self, data: bytes) -> int:
        self.raw.write(data)
        self.written += len(data)
        return len(data)

    def tell(self) -> int:
        return self.written

    def flush(self) -> None:
        self.raw.flush()


def serve_in_thread(server: http.server.ThreadingHTTPServer) -> threading.Thread:
    thread = threading.Thread(target=server.serve_forever, kwargs={'poll_interval': 0.1},
                              daemon=True, name='dashboard-http')
    thread.start()
    return thread
