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
No step of the browser's wall clock can hold an OK on the page (issue 31 item 1).

Found by an outside review: with the browser's clock stepped back an hour while the dashboard
stalled without a network error, the page's 1 s silence rule (on Date.now) showed a green OK.
Here a real headless Chromium opens the page of a real server; the page's wall clock (Date,
Date.now) is shifted by an hour either way with a script the browser runs before the page's own
(CDP), and the server's event stream stalls with its connection open (every snapshot blocks).
The page must show NO DATA after 1 s of silence, measured on its monotonic clock, not sooner
and not never.
"""

from __future__ import annotations

import threading
import time

import pytest

from test_dashboard import chromium_driver
import test_dashboard_security

served = test_dashboard_security.served

SHIFT_DATE = """
(() => {
  const RealDate = Date;
  let shift = 0;
  class ShiftedDate extends RealDate {
    constructor(...args) { if (args.length) super(...args); else super(RealDate.now() + shift); }
    static now() { return RealDate.now() + shift; }
  }
  window.Date = ShiftedDate;
  window.__shiftClock = (ms) => { shift += ms; return ShiftedDate.now() - RealDate.now(); };
})();
"""
HOUR_MS = 3_600_000
SHOWN_S = 10.0
"""Bound on how late the page shows NO DATA on a saturated machine (idle: ~1.1 s)."""
SILENCE_S = 1.0
"""The page's silence rule (app.js SILENCE_MS)."""


class Gate:
    """Wraps state.snapshot: closed, every snapshot (so every event and poll) blocks."""

    def __init__(self, snapshot) -> None:
        self.inner = snapshot
        self.open = threading.Event()
        self.open.set()
        self.last_out = time.monotonic()

    def __call__(self, history: bool = False) -> dict:
        self.open.wait()
        out = self.inner(history=history)
        self.last_out = time.monotonic()
        return out


@pytest.mark.parametrize('shift_ms', [-HOUR_MS, HOUR_MS])
def test_a_wall_clock_step_during_a_stall_never_holds_ok(served, shift_ms: int) -> None:
    from selenium.webdriver.common.by import By
    s = served()
    gate = Gate(s.state.snapshot)
    s.state.snapshot = gate
    running = [True]

    def feed() -> None:
        while running[0]:
            s.feed('OK')
            time.sleep(0.05)
    threading.Thread(target=feed, daemon=True).start()
    browser = chromium_driver()
    try:
        browser.execute_cdp_cmd('Page.addScriptToEvaluateOnNewDocument', {'source': SHIFT_DATE})
        browser.get(f'http://{s.host}/')
        text = lambda i: browser.find_element(By.ID, i).text  # noqa: E731

        def wait_state(want: str, timeout: float) -> float:
            start = time.monotonic()
            while time.monotonic() - start < timeout:
                if text('state') == want:
                    return time.monotonic()
                time.sleep(0.02)
            raise AssertionError(f"#state is {text('state')!r}, not {want!r}")

        wait_state('OK', SHOWN_S)
        for _ in range(2):                   # a step, then a second one the same way
            gate.open.clear()                # the stall: the stream stays open, says nothing
            closed_at = time.monotonic()
            assert abs(browser.execute_script(f'return window.__shiftClock({shift_ms})')) >= \
                HOUR_MS * 0.99
            shown_at = wait_state('NO DATA', SHOWN_S)
            silent = shown_at - gate.last_out
            print(f'shift {shift_ms / HOUR_MS:+.0f} h: NO DATA {shown_at - closed_at:.3f} s '
                  f'after the stall began, {silent:.3f} s after the last event')
            # not sooner than the silence rule (a forward step must not cut it short) ...
            assert silent >= SILENCE_S - 0.05, silent
            end = time.monotonic() + 0.5     # ... and it holds while the stall lasts
            while time.monotonic() < end:
                assert text('state') == 'NO DATA'
                time.sleep(0.05)
            gate.open.set()                  # the stream resumes: the live state again
            wait_state('OK', SHOWN_S)
    finally:
        running[0] = False
        gate.open.set()
        browser.quit()
