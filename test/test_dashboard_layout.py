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
A page no string can break and an operator reads at a glance (issue 31 items 4 and 7).

Found by an outside review: unbroken 80-character diagnostics strings (400 in the recorder's)
widened the grid until |det_jd| stood at x = 1773 px in a 1280 px window; OK and STOP had a
luminance contrast of 1.17:1 for a red-green colour-blind operator; the reason (~17 px) could
not be read at a distance; nothing drew attention to a change to STOP. Here a real headless
Chromium shows a real server's page at 1280x800 and 768x1024 with the longest strings the
server lets through, and the states' colours are read from the page and compared under
simulated colour-vision deficiencies (Machado, Oliveira and Fernandes 2009, severity 1.0).
"""

from __future__ import annotations

import re
import threading
import time

import numpy as np
import pytest

from test_dashboard import chromium_driver
import test_dashboard_security

served = test_dashboard_security.served
status = test_dashboard_security.status

MACHADO_2009 = {
    # Machado, Oliveira, Fernandes, "A Physiologically-based Model for Simulation of Color
    # Vision Deficiency", IEEE TVCG 15(6), 2009: severity 1.0, on linear RGB.
    'protanopia': [[0.152286, 1.052583, -0.204868], [0.114503, 0.786281, 0.099216],
                   [-0.003882, -0.048116, 1.051998]],
    'deuteranopia': [[0.367322, 0.860646, -0.227968], [0.280085, 0.672501, 0.047413],
                     [-0.011820, 0.042940, 0.968881]],
    'tritanopia': [[1.255528, -0.076749, -0.178779], [-0.078411, 0.930809, 0.147602],
                   [0.004733, 0.691367, 0.303900]],
}
SHOWN_S = 10.0
"""Bound on how late the page shows a change beside a saturated CPU (idle: ~0.1 s)."""
LONG = 'W' * 400
"""An unbroken string as long as any the server passes on (the recorder's message)."""


def linear(rgb: tuple[float, float, float]) -> np.ndarray:
    """Return sRGB (0..255) as linear RGB (0..1), the IEC 61966-2-1 transfer function."""
    c = np.asarray(rgb, dtype=float) / 255.0
    return np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)


def luminance(rgb: tuple[float, float, float], deficiency: str | None = None) -> float:
    """Return the WCAG 2 relative luminance, after simulating the deficiency if one is given."""
    lin = linear(rgb)
    if deficiency is not None:
        lin = np.clip(np.asarray(MACHADO_2009[deficiency]) @ lin, 0.0, 1.0)
    return float(lin @ [0.2126, 0.7152, 0.0722])


def contrast(a: tuple[float, float, float], b: tuple[float, float, float],
             deficiency: str | None = None) -> float:
    """Return the WCAG contrast ratio (1..21) of a and b as seen with deficiency."""
    la, lb = luminance(a, deficiency), luminance(b, deficiency)
    return (max(la, lb) + 0.05) / (min(la, lb) + 0.05)


def test_the_simulation_reproduces_the_reviews_finding() -> None:
    """The old OK (#1a8f2e) and STOP (#c0161b): 1.17:1 under deuteranopia, as reported."""
    old_ok, old_stop = (0x1a, 0x8f, 0x2e), (0xc0, 0x16, 0x1b)
    assert contrast(old_ok, old_stop, 'deuteranopia') == pytest.approx(1.17, abs=0.01)
    assert contrast((255, 255, 255), (0, 0, 0)) == pytest.approx(21.0, abs=1e-6)


def rgb(css: str) -> tuple[float, float, float]:
    values = [float(v) for v in re.findall(r'[\d.]+', css)[:3]]
    assert len(values) == 3, css
    return values[0], values[1], values[2]


class Feeder:
    """Feeds a served state at 20 Hz: a status, the stop flag, diagnostics, the recorder."""

    def __init__(self, s, **fields) -> None:
        self.s, self.fields, self.stop = s, fields, False
        self.diagnostics: dict[str, str] = {}
        self.recorder: tuple[str, str] | None = None
        self.running = True
        threading.Thread(target=self._run, daemon=True).start()

    def _run(self) -> None:
        while self.running:
            self.s.state.on_status({**status(**{k: v for k, v in self.fields.items()
                                                if k in ('level', 'stop')}),
                                    **{k: v for k, v in self.fields.items()
                                       if k not in ('level', 'stop')}})
            self.s.state.on_stop(self.stop)
            if self.diagnostics:
                self.s.state.on_diagnostics(self.diagnostics)
            if self.recorder:
                self.s.state.on_recorder(*self.recorder)
            time.sleep(0.05)


def wait_for(check, timeout: float, what: str):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        value = check()
        if value:
            return value
        time.sleep(0.05)
    raise AssertionError(f'not within {timeout} s: {what}')


OVERFLOW = """
const w = document.documentElement.clientWidth, out = [];
for (const e of document.querySelectorAll('body *')) {
  const r = e.getBoundingClientRect();
  if (r.width > 0 && (r.right > w + 0.5 || r.left < -0.5)) out.push(e.id || e.tagName);
}
const det = document.getElementById('det-jd').getBoundingClientRect();
return [w, document.documentElement.scrollWidth, out, det.right];
"""


@pytest.mark.parametrize('width, height', [(1280, 800), (768, 1024)])
def test_no_string_pushes_anything_off_screen(served, width: int, height: int) -> None:
    s = served()
    handler = s.http.RequestHandlerClass
    handler.backend = handler.backend._replace(incidents=lambda: [
        {'name': 'incident_' + 'N' * 200, 'time': 'T' * 100, 'reason': LONG,
         'size_bytes': 10**12, 'recorded': False}])
    s.state.stale_after_s = 5.0                      # (the feeding thread may starve a while)
    feed = Feeder(s, level='STOP', stop=True, reason_text=LONG)
    feed.stop = True
    feed.diagnostics = {f'{k:02d}' + 'K' * 70 + '_rate_hz': 'V' * 80 for k in range(40)}
    feed.recorder = ('ERROR', LONG)
    browser = chromium_driver()
    try:
        browser.set_window_size(width, height)
        browser.get(f'http://{s.host}/')
        text = lambda i: browser.execute_script(  # noqa: E731  (cut text included)
            f"return document.getElementById('{i}').textContent")
        wait_for(lambda: text('state') == 'STOP', SHOWN_S, 'STOP')
        wait_for(lambda: 'KKKK' in text('inputs') and 'TTTT' in text('incidents') and
                 'WWWW' in text('recorder') and 'WWWW' in text('reason'), SHOWN_S,
                 'every long string drawn')
        inner = browser.execute_script('return window.innerWidth')
        assert abs(inner - width) <= 20, inner
        client, scroll, out, det_right = browser.execute_script(OVERFLOW)
        print(f'{width}x{height}: viewport {client} px, page {scroll} px, |det_jd| right edge '
              f'at {det_right:.0f} px')
        assert scroll <= client and not out, (client, scroll, out)
        assert 0 < det_right <= client
        cut = browser.execute_script(                 # cut cells keep the whole text on hover
            "return [...document.querySelectorAll('#inputs th, #incidents td')]"
            '.map(c => c.title.length)')
        assert 80 in cut and len(LONG) + len(' (not written by the recorder)') in cut, cut
    finally:
        feed.running = False
        browser.quit()


def test_states_by_shape_text_and_a_colour_contrast_every_operator_sees(served) -> None:
    from selenium.webdriver.common.by import By
    s = served()
    s.state.stale_after_s = 5.0                      # (the feeding thread may starve a while)
    feed = Feeder(s, level='OK', stop=False, reason_text='NONE')
    browser = chromium_driver()
    try:
        browser.get(f'http://{s.host}/')
        text = lambda i: browser.find_element(By.ID, i).text  # noqa: E731

        def look(state: str) -> list:
            """Read the light's style while it shows state (one script: nothing in between)."""
            return wait_for(lambda: browser.execute_script(
                "const l = getComputedStyle(document.getElementById('light'));"
                f"if (document.getElementById('state').textContent !== '{state}') return null;"
                'return [l.backgroundColor, l.borderRadius, l.clipPath, l.borderStyle];'),
                SHOWN_S, state)
        ok = look('OK')
        alerts = browser.execute_script('return window.dashboardAlerts')
        feed.fields['level'], feed.stop = 'STOP', True
        stop = look('STOP')
        # (>=: a stall of this machine past the page's 1 s rule shows NO DATA, and its end
        # another change to STOP)
        assert browser.execute_script('return window.dashboardAlerts') >= alerts + 1
        assert 'to STOP from ' in text('last-change'), text('last-change')
        # shape: a circle for OK, an octagon (8 points) for STOP
        assert ok[1] == '50%' and ok[2] == 'none', ok
        assert stop[2].startswith('polygon') and stop[2].count(',') == 7, stop
        # colour: >= 3:1 between OK and STOP for every common deficiency
        ratios = {d: contrast(rgb(ok[0]), rgb(stop[0]), d) for d in MACHADO_2009}
        ratios['normal'] = contrast(rgb(ok[0]), rgb(stop[0]))
        print('OK', ok[0], 'STOP', stop[0], {d: round(r, 2) for d, r in ratios.items()})
        assert min(ratios.values()) >= 3.0, ratios
        size = browser.execute_script(
            "return parseFloat(getComputedStyle(document.getElementById('reason')).fontSize)")
        assert size >= 32.0, size                     # readable at 3 m
        browser.execute_script("document.body.classList.add('flash')")   # the flash is styled
        assert browser.execute_script(
            "return getComputedStyle(document.querySelector('main')).animationName") == 'flash'
        browser.find_element(By.ID, 'sound').click()  # the optional sound (a user gesture)
        feed.fields['level'], feed.stop = 'OK', False
        wait_for(lambda: text('state') == 'OK', SHOWN_S, 'OK again')
        feed.fields['level'], feed.stop = 'STOP', True
        wait_for(lambda: text('state') == 'STOP', SHOWN_S, 'STOP again')
        assert browser.execute_script('return window.dashboardAlerts') >= alerts + 2
        beeps = browser.execute_script('return window.dashboardBeeps || 0')
        print(f'beeps: {beeps}')
        assert beeps >= 1
        s.state.stale_after_s = 0.5
        feed.running = False                          # NO DATA: a dashed square, grey
        nodata = look('NO DATA')
        assert nodata[3] == 'dashed' and nodata[2] == 'none', nodata
    finally:
        feed.running = False
        browser.quit()
