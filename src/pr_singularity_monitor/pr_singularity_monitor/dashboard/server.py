"""The dashboard's HTTP server, on the standard library (http.server, threads): one page with
its assets, JSON status, server-sent events, the guarded reset, incident downloads. No ROS.

Why the standard library: the page needs one GET per asset, one JSON endpoint, one event
stream and one POST; http.server's ThreadingHTTPServer serves that with no dependency to pin,
audit or keep alive in a clinic that runs offline. Server-sent events rather than WebSocket:
one-way push is all the page needs, and browsers reconnect by themselves.
"""

from __future__ import annotations

import http.server
import json
import pathlib
import re
import threading
import time
import typing
import zipfile

from . import auth
from .state import DashboardState

STATIC = pathlib.Path(__file__).resolve().parent / "static"
TYPES = {".html": "text/html; charset=utf-8", ".js": "text/javascript; charset=utf-8",
         ".css": "text/css; charset=utf-8", ".svg": "image/svg+xml", ".png": "image/png"}
MAX_PUSH_HZ = 30.0
HEARTBEAT_S = 0.25
INCIDENT_NAME = re.compile(r"^[A-Za-z0-9_.-]+$")


class Backend(typing.NamedTuple):
    """What the server needs from the node: the state, the reset call and the incidents."""

    state: DashboardState
    reset: typing.Callable[[], tuple[bool, str]]          # calls /singularity/reset
    allow_reset: bool
    token: str
    incidents: typing.Callable[[], list[dict[str, typing.Any]]]
    incident_path: typing.Callable[[str], pathlib.Path | None]
    log: typing.Callable[[str], None]


def make_server(host: str, port: int, backend: Backend) -> http.server.ThreadingHTTPServer:
    handler = type("Handler", (_Handler,), {"backend": backend})
    server = http.server.ThreadingHTTPServer((host, port), handler)
    server.daemon_threads = True
    return server


class _Handler(http.server.BaseHTTPRequestHandler):
    backend: Backend
    protocol_version = "HTTP/1.1"
    server_version = "pr-singularity-dashboard"

    def log_message(self, format: str, *args: typing.Any) -> None:  # noqa: A002 (stdlib API)
        pass                                       # requests are not logged (30 Hz events)

    # --- GET ---------------------------------------------------------------------------

    def do_GET(self) -> None:  # noqa: N802 (stdlib API)
        path = self.path.split("?", 1)[0]
        if path in ("/", "/index.html"):
            self._file(STATIC / "index.html")
        elif path.startswith("/static/"):
            name = path[len("/static/"):]
            files = {p.name: p for p in STATIC.iterdir() if p.is_file()}
            if name in files:
                self._file(files[name])
            else:
                self._json(404, {"error": "not found"})
        elif path == "/api/status":
            self._json(200, self.backend.state.snapshot(history="history" in self.path))
        elif path == "/api/events":
            self._events()
        elif path == "/api/incidents":
            self._json(200, {"incidents": self.backend.incidents()})
        elif path.startswith("/api/incidents/"):
            self._incident(path[len("/api/incidents/"):])
        else:
            self._json(404, {"error": "not found"})

    def _file(self, path: pathlib.Path) -> None:
        body = path.read_bytes()
        self.send_response(200)
        self.send_header("Content-Type", TYPES.get(path.suffix, "application/octet-stream"))
        self.send_header("Content-Length", str(len(body)))
        self.send_header("Cache-Control", "no-cache")
        self.end_headers()
        self.wfile.write(body)

    def _json(self, code: int, payload: typing.Any) -> None:
        body = json.dumps(payload, allow_nan=False).encode()
        self.send_response(code)
        self.send_header("Content-Type", "application/json")
        self.send_header("Content-Length", str(len(body)))
        self.send_header("Cache-Control", "no-store")
        self.end_headers()
        self.wfile.write(body)

    def _events(self) -> None:
        """Server-sent events: the snapshot at most 30 times a second, a change of state at
        once, and at least every 0.25 s (so silence shows as NO DATA within that)."""
        state = self.backend.state
        self.send_response(200)
        self.send_header("Content-Type", "text/event-stream")
        self.send_header("Cache-Control", "no-store")
        self.send_header("Connection", "close")
        self.end_headers()
        self.close_connection = True
        version, shown, last = -1, None, 0.0
        first = True
        try:
            while True:
                version = state.wait(version, HEARTBEAT_S)
                now = time.monotonic()
                current = state.state()
                if current == shown and now - last < 1.0 / MAX_PUSH_HZ:
                    time.sleep(1.0 / MAX_PUSH_HZ - (now - last))
                snap = state.snapshot(history=first)
                first = False
                data = json.dumps(snap, allow_nan=False)
                self.wfile.write(f"data: {data}\n\n".encode())
                self.wfile.flush()
                shown, last = snap["state"], time.monotonic()
        except (BrokenPipeError, ConnectionResetError, OSError):
            return

    def _incident(self, name: str) -> None:
        name = name.removesuffix(".zip")
        path = self.backend.incident_path(name) if INCIDENT_NAME.match(name) else None
        if path is None:
            self._json(404, {"error": f"no incident {name}"})
            return
        self.send_response(200)
        self.send_header("Content-Type", "application/zip")
        self.send_header("Content-Disposition", f'attachment; filename="{name}.zip"')
        self.send_header("Connection", "close")
        self.end_headers()
        self.close_connection = True
        with zipfile.ZipFile(_Unseekable(self.wfile), "w", zipfile.ZIP_STORED) as zf:
            for file in sorted(path.iterdir()):
                zf.write(file, f"{name}/{file.name}")

    # --- POST --------------------------------------------------------------------------

    def do_POST(self) -> None:  # noqa: N802 (stdlib API)
        try:
            length = int(self.headers.get("Content-Length") or 0)
        except ValueError:
            self._json(400, {"success": False, "message": "bad Content-Length"})
            return
        if length > 0:
            self.rfile.read(min(length, 65536))
        if self.path.split("?", 1)[0] != "/api/reset":
            self._json(404, {"error": "not found"})
            return
        b = self.backend
        if not b.allow_reset:
            self._json(403, {"success": False, "message": "reset from the dashboard is disabled "
                             "(parameter allow_reset)"})
            return
        if not auth.authorized(self.headers.get("Authorization"), b.token):
            b.log(f"dashboard reset refused: no or wrong token (from {self.client_address[0]})")
            self.send_response(401)
            body = json.dumps({"success": False, "message": "a valid token is needed"}).encode()
            self.send_header("WWW-Authenticate", 'Bearer realm="pr-singularity-monitor"')
            self.send_header("Content-Type", "application/json")
            self.send_header("Content-Length", str(len(body)))
            self.end_headers()
            self.wfile.write(body)
            return
        success, message = b.reset()
        b.log(f"dashboard reset from {self.client_address[0]}: {message}")
        self._json(200, {"success": success, "message": message})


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
    thread = threading.Thread(target=server.serve_forever, kwargs={"poll_interval": 0.1},
                              daemon=True, name="dashboard-http")
    thread.start()
    return thread
