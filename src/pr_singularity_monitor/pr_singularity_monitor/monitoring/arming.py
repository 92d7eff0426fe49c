# Copyright 2026 pr-singularity-monitor maintainers
# SPDX-License-Identifier: Apache-2.0
"""
When the stop may reach the builders' stack: the arming of singularity_external_stop.

Their reference generators latch external_stop on the first true and never clear it (ref_pose,
dmp_ref_gen, ...), so a stop that is true at start-up (our NO_DATA stop) would end every run
before it begins. The external stop is therefore false until the monitor is armed: armed after
arm_window_s of clean, fresh, safe samples since start or since the last reset; after that it
follows the latched stop (true, held). A restart that restores a latched stop from the state file
is armed at once: that stop was real. Pure logic, no ROS.
"""

from __future__ import annotations

import math


class Arming:
    """Armed flag and the two outputs derived from it (external stop, OK pin)."""

    def __init__(self, window_s: float) -> None:
        """Start disarmed; window_s (s) of clean samples arm."""
        if not (math.isfinite(window_s) and window_s >= 0.0):
            raise ValueError(f'arm_window_s must be >= 0, got {window_s}')
        self.window_s = window_s
        self.armed = False
        self._clean_since: float | None = None
        self._was_stopped = True

    def restore_latched(self) -> None:
        """Arm at once for a stop latched by a previous run, so that the stop goes out."""
        self.armed = True
        self._was_stopped = True

    def sample(self, clean: bool, now: float) -> bool:
        """
        Feed one judged sample; return True when this sample arms the monitor.

        clean = fresh, valid, level not STOP and no stop held.
        """
        if self.armed:
            return False
        if not clean:
            self._clean_since = None
            return False
        if self._clean_since is None:
            self._clean_since = now
        if now - self._clean_since >= self.window_s:
            self.armed = True
            return True
        return False

    def stop_state(self, stopped: bool) -> None:
        """Follow the latch: a cleared stop after arming (a reset) disarms until a new window."""
        if self.armed and self._was_stopped and not stopped:
            self.armed = False
            self._clean_since = None
        self._was_stopped = stopped

    def external_stop(self, stopped: bool) -> bool:
        """Return singularity_external_stop: never true before arming, then the latched stop."""
        return self.armed and stopped

    def ok(self, stopped: bool) -> bool:
        """Return singularity_ok, in their sing_pin sense (true = OK): armed and not stopped."""
        return self.armed and not stopped
