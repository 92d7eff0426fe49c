"""What the dashboard shows, pure (no ROS, no HTTP): the newest status as JSON, the last 30 s
of |det_jd| and Omega_min, the input rates and ages from /diagnostics, and NO DATA whenever
the statuses stop (never a stale OK). Thread-safe: the ROS thread writes, HTTP threads read."""

from __future__ import annotations

import collections
import math
import threading
import time
import typing

from ..monitoring.pose_input import stamp_seconds

HISTORY_S = 30.0
LEVELS = {0: "OK", 1: "WARN", 2: "STOP"}
ACTUATORS = ("1 (q13)", "2 (q23)", "3 (q33)", "4 (q42)")


def number(value: float) -> float | None:
    """JSON has no NaN or infinity: null."""
    value = float(value)
    return value if math.isfinite(value) else None


def way_out(escape_q: typing.Sequence[float | None], stop: bool) -> str:
    """The escape direction in words: which actuators to lengthen or shorten, largest first."""
    if not all(v is not None and math.isfinite(v) for v in escape_q):
        return ("no way out can be computed at this pose (singular Jacobian or no data): "
                "move the actuators by hand, slowly, and watch |det_jd|") if stop else ""
    order = sorted(range(4), key=lambda k: -abs(escape_q[k]))
    parts = [f"{'lengthen' if escape_q[k] > 0 else 'shorten'} actuator {ACTUATORS[k]}"
             for k in order if abs(escape_q[k]) >= 0.2]
    text = ", ".join(parts) if parts else "any small actuator motion"
    return f"way out: {text} (unit direction {', '.join(f'{v:+.2f}' for v in escape_q)})"


class DashboardState:
    """Newest status, history, diagnostics; `version` rises with every change (push trigger)."""

    def __init__(self, stale_after_s: float = 0.5, clock: typing.Callable[[], float] = time.monotonic
                 ) -> None:
        self.stale_after_s = stale_after_s
        self.clock = clock
        self.lock = threading.Condition()
        self.status: dict[str, typing.Any] | None = None
        self.stop_flag: bool | None = None
        self.received_at: float | None = None
        self.stop_received_at: float | None = None
        self.history: collections.deque[tuple[float, float | None, float | None]] = \
            collections.deque()
        self.inputs: dict[str, str] = {}
        self.version = 0

    # --- writers (ROS thread) -------------------------------------------------------------

    def on_status(self, fields: dict[str, typing.Any]) -> None:
        now = self.clock()
        with self.lock:
            self.status, self.received_at = fields, now
            self.history.append((now, fields["det_jd"], fields["omega_min_deg"]))
            while self.history and now - self.history[0][0] > HISTORY_S:
                self.history.popleft()
            self.version += 1
            self.lock.notify_all()

    def on_stop(self, stopped: bool) -> None:
        with self.lock:
            changed = stopped != self.stop_flag
            self.stop_flag, self.stop_received_at = stopped, self.clock()
            if changed:
                self.version += 1
                self.lock.notify_all()

    def on_diagnostics(self, values: dict[str, str]) -> None:
        with self.lock:
            self.inputs = {k: v for k, v in values.items()
                           if k.endswith(("_rate_hz", "_age_s", "_accepted_s"))}

    # --- readers (HTTP threads) ------------------------------------------------------------

    def state(self) -> str:
        """OK / WARN / STOP, or NO DATA when no status came for stale_after_s."""
        with self.lock:
            return self._state()

    def _state(self) -> str:
        now = self.clock()
        if self.status is None or self.received_at is None or \
                now - self.received_at > self.stale_after_s:
            return "NO DATA"
        if self.status["stop"] or self.stop_flag:
            return "STOP"
        return self.status["level"]

    def snapshot(self, history: bool = False) -> dict[str, typing.Any]:
        """GET /api/status (and the pushed events): the newest status, with `state`."""
        with self.lock:
            state = self._state()
            now = self.clock()
            if self.status is None:
                out: dict[str, typing.Any] = {"stop": True, "level": "STOP", "det_jd": None,
                                              "omega_deg": [None] * 6, "omega_min_deg": None,
                                              "dominant_pair": "", "reason_text": "no status yet",
                                              "stamp": None, "age_s": None}
            else:
                out = dict(self.status)
                out["age_s"] = number(now - self.received_at) if self.received_at else None
            if state in ("NO DATA", "STOP"):           # silence never reads safe
                out["stop"], out["level"] = True, "STOP"
            out["state"] = state
            out["way_out"] = way_out(out.get("escape_q") or [None] * 4, out["stop"])
            out["inputs"] = dict(self.inputs)
            if history:
                out["history"] = [[number(t - now), d, o] for t, d, o in self.history]
            return out

    def wait(self, version: int, timeout: float) -> int:
        """Block until version changes or timeout; the current version."""
        with self.lock:
            self.lock.wait_for(lambda: self.version != version, timeout)
            return self.version


def status_fields(msg: typing.Any) -> dict[str, typing.Any]:
    """pr_msgs/SingularityStatus -> the JSON fields of /api/status."""
    pair = [int(v) for v in msg.dominant_pair]
    return {
        "stop": bool(msg.stop),
        "level": LEVELS.get(int(msg.level), "STOP"),
        "det_jd": number(msg.det_jd),
        "omega_deg": [number(v) for v in msg.omega_deg],
        "omega_min_deg": number(msg.omega_min_deg),
        "dominant_pair": f"{pair[0]}-{pair[1]}" if all(pair) else "",
        "reason": int(msg.reason),
        "reason_text": msg.reason_text,
        "stamp": stamp_seconds(msg.header.stamp),
        "det_jd_limit": number(msg.limits.det_jd_limit),
        "omega_limit_deg": number(msg.limits.omega_limit_deg),
        "omega_limits_deg": [number(v) for v in msg.limits.omega_limits_deg],
        "warn_margin": number(msg.limits.warn_margin),
        "speed_scale": number(msg.speed_scale),
        "time_to_limit_s": (None if math.isnan(msg.time_to_limit_s) else
                            ("inf" if math.isinf(msg.time_to_limit_s) else msg.time_to_limit_s)),
        "escape_q": [number(v) for v in msg.escape_q],
    }
