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
What the dashboard shows, pure (no ROS, no HTTP), never a stale OK.

The newest status as JSON, the last 30 s of |det_jd| and Omega_min, the input rates and ages
from /diagnostics, and NO DATA whenever the statuses stop, are stamped long ago, or the stop
topic falls silent (never a stale OK). Thread-safe: the ROS thread writes, HTTP threads read.
"""

from __future__ import annotations

import collections
import math
import threading
import time
import typing

from ..monitoring.pose_input import stamp_seconds

HISTORY_S = 30.0
LEVELS = {0: 'OK', 1: 'WARN', 2: 'STOP'}
ACTUATORS = ('1 (q13)', '2 (q23)', '3 (q33)', '4 (q42)')
INPUT_SUFFIXES = ('_rate_hz', '_age_s', '_accepted_s')
MAX_INPUTS = 32
MAX_TEXT = 80
DIAGNOSTICS_STALE_S = 3.0
"""The monitor's /diagnostics come every diagnostics_period_s (1 s): older input rates are
blanked."""
RECORDER_STALE_S = 10.0
CONFLICT_HOLD_S = 1.0
BLANK = {'stop': True, 'level': 'STOP', 'det_jd': None, 'omega_deg': [None] * 6,
         'omega_min_deg': None, 'dominant_pair': '', 'reason': None, 'reason_text': '',
         'stamp': None, 'age_s': None, 'received_age_s': None, 'det_jd_limit': None,
         'omega_limit_deg': None, 'warn_margin': None, 'speed_scale': None,
         'time_to_limit_s': None, 'escape_q': [None] * 4}
"""/api/status under NO DATA: every number blanked."""


def number(value: float) -> float | None:
    """JSON has no NaN or infinity: null."""
    value = float(value)
    return value if math.isfinite(value) else None


def way_out(escape_q: typing.Sequence[float | None], stop: bool) -> str:
    """
    Describe the escape direction in words.

    Which actuators to lengthen or shorten, largest first.
    """
    if not all(v is not None and math.isfinite(v) for v in escape_q):
        return ('no way out can be computed at this pose (singular Jacobian or no data): '
                'move the actuators by hand, slowly, and watch |det_jd|') if stop else ''
    order = sorted(range(4), key=lambda k: -abs(escape_q[k]))
    parts = [f"{'lengthen' if escape_q[k] > 0 else 'shorten'} actuator {ACTUATORS[k]}"
             for k in order if abs(escape_q[k]) >= 0.2]
    text = ', '.join(parts) if parts else 'any small actuator motion'
    return f"way out: {text} (unit direction {', '.join(f'{v:+.2f}' for v in escape_q)})"


class DashboardState:
    """
    Newest status, history, diagnostics; `version` rises with every change (push trigger).

    clock is the receipt clock (monotonic, s); node_clock the clock status stamps are judged
    against (the node clock: system time, or /clock under use_sim_time).
    """

    def __init__(self, stale_after_s: float = 0.5,
                 clock: typing.Callable[[], float] = time.monotonic,
                 node_clock: typing.Callable[[], float] = time.time) -> None:
        self.stale_after_s = stale_after_s
        self.clock = clock
        self.node_clock = node_clock
        self.lock = threading.Condition()
        self.status: dict[str, typing.Any] | None = None
        self.stop_flag: bool | None = None
        self.stop_silent = False
        self.conflict = ''                   # more than one publisher in the graph
        self.interleaved = ''                # ... or seen in the data (sequence numbers)
        self.interleaved_until = -math.inf
        self.received_at: float | None = None
        self.stop_received_at: float | None = None
        self.history: collections.deque[tuple[float, float | None, float | None]] = \
            collections.deque()
        self.inputs: dict[str, str] = {}
        self.inputs_at: float | None = None
        self.recorder: dict[str, str] | None = None
        self.recorder_at: float | None = None
        self.recorder_alarm: dict[str, typing.Any] | None = None   # sticky until acknowledged
        self.sources: dict[str, dict[str, str]] = {}
        self.version = 0

    # --- writers (ROS thread) -------------------------------------------------------------

    def on_status(self, fields: dict[str, typing.Any]) -> None:
        now = self.clock()
        with self.lock:
            self.status, self.received_at = fields, now
            self.history.append((now, fields['det_jd'], fields['omega_min_deg']))
            while self.history and now - self.history[0][0] > HISTORY_S:
                self.history.popleft()
            self._changed()

    def on_stop(self, stopped: bool) -> None:
        with self.lock:
            changed = stopped != self.stop_flag or self.stop_silent
            self.stop_flag, self.stop_received_at = bool(stopped), self.clock()
            self.stop_silent = False
            if changed:
                self._changed()

    def on_stop_silent(self) -> None:
        """
        Note that the stop topic missed its deadline.

        Its last value is no longer the monitor's.
        """
        with self.lock:
            if not self.stop_silent:
                self.stop_silent = True
                self._changed()

    def on_publishers(self, why: str) -> None:
        """
        More than one publisher of the monitor's status or stop flag ('' = one again).

        A second publisher may be forged (the graph is unauthenticated): the page cannot tell
        which is the monitor, so it shows NO DATA, never either one's state.
        """
        with self.lock:
            if why != self.conflict:
                self.conflict = why
                self._changed()

    def on_interleaved(self, why: str, hold_s: float = CONFLICT_HOLD_S) -> None:
        """
        Note samples of one topic from two writers (a sequence number not rising).

        NO DATA for hold_s after the last one (a restarted monitor costs that once).
        """
        with self.lock:
            self.interleaved, self.interleaved_until = why, self.clock() + hold_s
            self._changed()

    def on_diagnostics(self, values: dict[str, str]) -> None:
        """Take the monitor's input rates and ages (text, at most MAX_INPUTS short entries)."""
        kept = {}
        for key, value in values.items():
            if key.endswith(INPUT_SUFFIXES) and len(kept) < MAX_INPUTS:
                kept[str(key)[:MAX_TEXT]] = str(value)[:MAX_TEXT]
        with self.lock:
            self.inputs, self.inputs_at = kept, self.clock()

    def on_recorder(self, level: str, message: str) -> None:
        """
        Take the incident recorder's own /diagnostics (e.g. an incident lost to a full disk).

        An ERROR (an incident LOST) stays as `recorder_alarm` until acknowledged
        (ack_recorder): a later OK, forged or not, cannot hide it.
        """
        with self.lock:
            self.recorder = {'level': str(level)[:MAX_TEXT], 'message': str(message)[:400]}
            self.recorder_at = self.clock()
            if self.recorder['level'] == 'ERROR':
                count = self.recorder_alarm['count'] + 1 if self.recorder_alarm else 1
                first = self.recorder_alarm['message'] if self.recorder_alarm else \
                    self.recorder['message']
                self.recorder_alarm = {'message': first, 'count': count,
                                       'latest': self.recorder['message']}
                if count == 1:
                    self._changed()

    def ack_recorder(self) -> bool:
        """Clear the recorder's alarm (the operator acknowledged it); False if there was none."""
        with self.lock:
            had = self.recorder_alarm is not None
            self.recorder_alarm = None
            self._changed()
            return had

    def on_sources(self, sources: dict[str, dict[str, str]]) -> None:
        """Who says what: per line of the page, the node behind it and a mark ('' = none)."""
        kept = {str(k)[:MAX_TEXT]: {'from': str(v.get('from', ''))[:400],
                                    'marked': str(v.get('marked', ''))[:400]}
                for k, v in list(sources.items())[:8]}
        with self.lock:
            if kept != self.sources:
                self.sources = kept
                self._changed()

    def _changed(self) -> None:
        self.version += 1
        self.lock.notify_all()

    # --- readers (HTTP threads) ------------------------------------------------------------

    def state(self) -> str:
        """OK / WARN / STOP, or NO DATA when the data is stale (see no_data_reason)."""
        with self.lock:
            return self._state()

    def _no_data_reason(self) -> str:
        """Why the newest status cannot be shown as current; '' when it can."""
        if self.conflict:
            return self.conflict
        if self.clock() < self.interleaved_until:
            return self.interleaved
        if self.status is None or self.received_at is None:
            return 'no status from the monitor yet'
        age = self.clock() - self.received_at
        if age > self.stale_after_s:
            return f'no status from the monitor for {age:.1f} s (inputs or monitor silent)'
        stamp = self.status.get('stamp')
        if stamp is None or not math.isfinite(stamp):
            return 'the status has no valid stamp'
        stamp_age = self.node_clock() - stamp
        if stamp_age > self.stale_after_s:
            return f'the newest status is stamped {stamp_age:.1f} s ago (old data)'
        if stamp_age < -self.stale_after_s:
            return f'the newest status is stamped {-stamp_age:.1f} s in the future'
        if self.stop_silent:
            return 'the stop topic fell silent (deadline missed): the monitor may be gone'
        if self.stop_flag is None:
            return 'no stop flag from the monitor yet'
        return ''

    def _state(self) -> str:
        if self._no_data_reason():
            return 'NO DATA'
        if self.status['stop'] or self.stop_flag:
            return 'STOP'
        return self.status['level']

    def snapshot(self, history: bool = False) -> dict[str, typing.Any]:
        """
        GET /api/status (and the pushed events): the newest status, with `state`.

        Under NO DATA every number is null and the inputs are empty: no value outlives its
        data. `reason_text` then says why there is no data.
        """
        with self.lock:
            why = self._no_data_reason()
            state = 'NO DATA' if why else self._state()
            now = self.clock()
            if why:
                out: dict[str, typing.Any] = dict(BLANK, reason_text=why)
            else:
                out = dict(self.status)
                out['age_s'] = number(self.node_clock() - out['stamp'])
                out['received_age_s'] = number(now - self.received_at)
            if state in ('NO DATA', 'STOP'):           # silence never reads safe
                out['stop'], out['level'] = True, 'STOP'
            out['state'] = state
            out['way_out'] = '' if why else way_out(out.get('escape_q') or [None] * 4,
                                                    out['stop'])
            fresh = self.inputs_at is not None and now - self.inputs_at <= DIAGNOSTICS_STALE_S
            out['inputs'] = dict(self.inputs) if fresh and not why else {}
            heard = self.recorder_at is not None and now - self.recorder_at <= RECORDER_STALE_S
            out['recorder'] = dict(self.recorder) if heard and self.recorder else None
            out['recorder_alarm'] = dict(self.recorder_alarm) if self.recorder_alarm else None
            out['sources'] = {k: dict(v) for k, v in self.sources.items()}
            if history:
                out['history'] = [[number(t - now), d, o] for t, d, o in self.history]
            return out

    def wait(self, version: int, timeout: float) -> int:
        """Block until version changes or timeout; the current version."""
        with self.lock:
            self.lock.wait_for(lambda: self.version != version, timeout)
            return self.version


def status_fields(msg: typing.Any) -> dict[str, typing.Any]:
    """pr_singularity_monitor_msgs/SingularityStatus -> the JSON fields of /api/status."""
    pair = [int(v) for v in msg.dominant_pair]
    return {
        'stop': bool(msg.stop),
        'level': LEVELS.get(int(msg.level), 'STOP'),
        'det_jd': number(msg.det_jd),
        'omega_deg': [number(v) for v in msg.omega_deg],
        'omega_min_deg': number(msg.omega_min_deg),
        'dominant_pair': f'{pair[0]}-{pair[1]}' if all(pair) else '',
        'reason': int(msg.reason),
        'reason_text': msg.reason_text,
        'stamp': stamp_seconds(msg.header.stamp),
        'det_jd_limit': number(msg.limits.det_jd_limit),
        'omega_limit_deg': number(msg.limits.omega_limit_deg),
        'omega_limits_deg': [number(v) for v in msg.limits.omega_limits_deg],
        'warn_margin': number(msg.limits.warn_margin),
        'speed_scale': number(msg.speed_scale),
        'time_to_limit_s': (None if math.isnan(msg.time_to_limit_s) else
                            ('inf' if math.isinf(msg.time_to_limit_s) else msg.time_to_limit_s)),
        'escape_q': [number(v) for v in msg.escape_q],
    }
