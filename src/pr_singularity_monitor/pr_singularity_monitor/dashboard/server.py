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
connection that is only waiting for (or trickling in) a request holds its slot only until a
new connection needs it: the oldest such idle connection is closed to make room, so a flood of
idle connections cannot lock the operator out. Beyond the cap a connection gets a 503 at once.
"""

from __future__ import annotations

import errno
import http.server
import ipaddress
import json
import os
import pathlib
import re
import socket
import stat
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
LOOPBACK_NAMES = ('127.0.0.1', 'localhost', '[::1]')
CSP = ("default-src 'self'; script-src 'self'; style-src 'self'; img-src 'self'; "
       "connect-src 'self'; object-src 'none'; base-uri 'none'; form-action 'none'; "
       "frame-ancestors 'none'")
SECURITY_HEADERS = (('Content-Security-Policy', CSP), ('X-Content-Type-Options', 'nosniff'),
                    ('X-Frame-Options', 'DENY'), ('Referrer-Policy', 'no-referrer'),
                    ('Cross-Origin-Opener-Policy', 'same-origin'),
                    ('Cross-Origin-Resource-Policy', 'same-origin'))
SERVER_NAME = 'pr-singularity-dashboard'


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


class DashboardServer(http.server.ThreadingHTTPServer):
    """ThreadingHTTPServer with a connection cap, idle eviction and a Host allow-list."""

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
        self.conns: dict[socket.socket, float | None] = {}   # socket -> idle since (None: busy)
        self.evicted: set[socket.socket] = set()
        self.conns_lock = threading.Lock()
        self.closing = False
        self.refused = 0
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
                self.evict_idle()            # out of descriptors: free one, do not spin
                time.sleep(0.02)
            raise

    def process_request(self, request: socket.socket, client_address: typing.Any) -> None:
        if self.closing or not (self.slots.acquire(blocking=False) or
                                (self.evict_idle() and self.slots.acquire(timeout=EVICT_WAIT_S))):
            self.refused += 1
            self._refuse(request)
            return
        with self.conns_lock:
            self.conns[request] = time.monotonic()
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
            known = self.conns.pop(request, False) is not False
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

    def set_idle(self, request: socket.socket, idle: bool) -> bool:
        """Mark a connection idle (waiting for a request) or busy; False if it was evicted."""
        with self.conns_lock:
            if request not in self.conns or request in self.evicted:
                return False
            self.conns[request] = time.monotonic() if idle else None
            return True

    def evict_idle(self) -> bool:
        """Close the connection idle longest (it only waits for or trickles in a request)."""
        with self.conns_lock:
            idle = [(since, sock) for sock, since in self.conns.items() if since is not None]
            if not idle:
                return False
            _, victim = min(idle, key=lambda item: item[0])
            self.conns[victim] = None        # no longer a candidate
            self.evicted.add(victim)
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

    def handle_one_request(self) -> None:
        if not self.server.set_idle(self.connection, True):
            self.close_connection = True
            return
        super().handle_one_request()

    def _begin(self) -> bool:
        """
        Begin every request: Host allowed, body read whole, then busy; False = answered or gone.

        Busy: no longer evictable (a request still trickling in can be closed to make room).
        """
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
        if not self.server.event_slots.acquire(blocking=False):
            self._json(503, {'error': 'too many event-stream clients'}, close=True, retry_after=1)
            return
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
            snap = state.snapshot(history=first)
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
        if self.path.split('?', 1)[0] != '/api/reset':
            self._json(404, {'error': 'not found'})
            return
        b = self.backend
        if not self._same_origin():
            b.log(f'dashboard reset refused: a cross-origin request (Origin '
                  f'{self.headers.get("Origin")!r:.80}, from {self.client_address[0]})')
            self._json(403, {'success': False, 'message': 'cross-origin requests are refused'},
                       close=True)
            return
        if not b.allow_reset:
            self._json(403, {'success': False, 'message': 'reset from the dashboard is disabled '
                             '(parameter allow_reset)'})
            return
        if not auth.authorized(self.headers.get('Authorization'), b.token):
            b.log(f'dashboard reset refused: no or wrong token (from {self.client_address[0]})')
            body = json.dumps({'success': False, 'message': 'a valid token is needed'}).encode()
            self.send_response(401)
            self.send_header('WWW-Authenticate', 'Bearer realm="pr-singularity-monitor"')
            self.send_header('Content-Type', 'application/json')
            self.send_header('Content-Length', str(len(body)))
            self.end_headers()
            self.wfile.write(body)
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

    It never follows a symlink (lstat, then O_NOFOLLOW and an fstat that must agree): a link
    planted in an incident folder cannot pull another file into a download.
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
        if not stat.S_ISREG(info.st_mode) or (info.st_dev, info.st_ino) != \
                (before.st_dev, before.st_ino):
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
