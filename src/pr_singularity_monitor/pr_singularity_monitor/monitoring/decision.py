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
The stop decision: limits, levels, reasons and the latch.

Pure logic, shared by the monitor node and the offline tools so that live and offline agree sample
for sample.
"""

from __future__ import annotations

import dataclasses
import enum
import functools
import math
import typing

from ..kinematics import AC_OMEGA_TOL_DEG, PAIR_LABELS, PAPER_DET_JD_LIMIT, PAPER_OMEGA_LIMIT_DEG

_PAIR_LIMBS = tuple((int(lab[0]), int(lab[1])) for lab in PAIR_LABELS)


class Level(enum.IntEnum):
    """Severity of one sample; values equal SingularityStatus LEVEL_* (our msgs package)."""

    OK = 0
    WARN = 1
    STOP = 2


class Reason(enum.IntFlag):
    """Why a sample is not OK; bit values equal SingularityStatus REASON_* (our msgs package)."""

    NONE = 0
    DET_BELOW_LIMIT = 1
    OMEGA_BELOW_LIMIT = 2
    AC_POINT = 4
    ASSEMBLY_MODE = 8
    STALE_INPUT = 16
    BAD_INPUT = 32
    NO_DATA = 64
    IK_MISMATCH = 128
    OUT_OF_WORKSPACE = 256
    LATCHED = 512
    PREDICTED = 1024       # WARN: the limit is less than prediction_horizon_s away; not a stop


@functools.lru_cache(maxsize=4096)
def reason_text(reason: Reason) -> str:
    """
    Readable, stable list of the flags set, e.g. 'DET_BELOW_LIMIT|OMEGA_BELOW_LIMIT'.

    Cached per value: the monitor formats one per published status.
    """
    names = [flag.name for flag in Reason if flag and flag in reason and flag.name]
    return '|'.join(names) if names else 'NONE'


OMEGA_LIMIT_FLOOR_DEG = 0.5
"""The least nonzero Omega limit (deg), single or per pair. Motion capture with 0.1 mm / 0.05 deg
noise (1 sigma, docs/fail-safety.md "Limits that mean something") moves the measured Omega of the
synthetic bags' 2,000 most nearly aligned poses by 0.14 deg (median sigma; up to 0.43 deg): below
about three of those sigmas an aligned pair (Omega 0) reads above the limit on more than 0.3 % of
samples, so a smaller limit cannot tell a singular pose from a clear one. 0 = not judged."""

DET_JD_LIMIT_FLOOR = 3e-4
"""The least det_jd_limit (m^2): three times the largest sigma of det_jd (9.7e-5 m^2) under the
same noise at the same poses. det_jd = 0 is the Type II singularity itself, so it is always
judged (no 0 here)."""


class LimitsError(ValueError):
    """Limits that cannot protect anything (NaN, negative, ...)."""


@dataclasses.dataclass(frozen=True)
class Limits:
    """Stop limits. Defaults: the paper's calibrated limits (sec. 4.2)."""

    det_jd_limit: float = PAPER_DET_JD_LIMIT
    omega_limit_deg: float = PAPER_OMEGA_LIMIT_DEG
    warn_margin: float = 0.2  # WARN when an index is below (1 + warn_margin) * its limit
    omega_limits_deg: tuple[float, ...] = ()
    """Per-pair Omega limits (deg), pairs 12 13 14 23 24 34; 0 = that pair is not judged.
    Empty (the default): omega_limit_deg applies to all six."""

    def __post_init__(self) -> None:
        for name in ('det_jd_limit', 'omega_limit_deg', 'warn_margin'):
            value = getattr(self, name)
            if not isinstance(value, (int, float)) or not math.isfinite(value):
                raise LimitsError(f'{name} must be a finite number, got {value!r}')
        if not DET_JD_LIMIT_FLOOR <= self.det_jd_limit < 1.0:
            raise LimitsError(f'det_jd_limit must be in [{DET_JD_LIMIT_FLOOR:g}, 1) m^2 (below '
                              'the floor the measurement noise decides), got '
                              f'{self.det_jd_limit}')
        if not OMEGA_LIMIT_FLOOR_DEG <= self.omega_limit_deg < 90.0:
            raise LimitsError(f'omega_limit_deg must be in [{OMEGA_LIMIT_FLOOR_DEG:g}, 90) deg '
                              '(below the floor the measurement noise decides; per-pair 0 in '
                              f'omega_limits_deg leaves a pair out), got {self.omega_limit_deg}')
        if not 0.0 <= self.warn_margin <= 10.0:
            raise LimitsError(f'warn_margin must be in [0, 10], got {self.warn_margin}')
        per_pair = tuple(self.omega_limits_deg)
        object.__setattr__(self, 'omega_limits_deg', per_pair)
        if per_pair:
            if len(per_pair) != 6:
                raise LimitsError(f'omega_limits_deg needs 6 values (pairs '
                                  f"{' '.join(PAIR_LABELS)}) or none, got {len(per_pair)}")
            for lab, value in zip(PAIR_LABELS, per_pair):
                if not (isinstance(value, (int, float)) and math.isfinite(value)
                        and (value == 0.0 or OMEGA_LIMIT_FLOOR_DEG <= value < 90.0)):
                    raise LimitsError(f'omega_limits_deg pair {lab} must be 0 (not judged) or '
                                      f'in [{OMEGA_LIMIT_FLOOR_DEG:g}, 90) deg (below the floor '
                                      f'the measurement noise decides), got {value!r}')
            if not any(per_pair):
                raise LimitsError('omega_limits_deg judges no pair (all 0): the Omega index '
                                  'would protect nothing; leave it empty to use omega_limit_deg')

    @property
    def pair_limits(self) -> tuple[float, ...]:
        """Return the six Omega limits in force (deg), 0 where a pair is not judged."""
        return self.omega_limits_deg or (self.omega_limit_deg,) * 6

    @property
    def unjudged_pairs(self) -> tuple[str, ...]:
        """Labels of the pairs that are not judged ('14', ...); empty with the scalar limit."""
        return tuple(lab for lab, v in zip(PAIR_LABELS, self.pair_limits) if v == 0.0)


def judged_omega(omega_deg: typing.Sequence[float],
                 limits: Limits) -> tuple[float, tuple[int, int], float]:
    """
    (Omega_min, its pair (1-based limbs), min ratio Omega_ij / limit_ij) over judged pairs.

    A NaN Omega of a judged pair makes all three NaN (never safe); pairs whose limit is 0 are
    left out. With the scalar limit this is the plain minimum over the six.
    """
    best, pair, ratio = math.inf, (0, 0), math.inf
    for value, lim, limbs in zip(omega_deg, limits.pair_limits, _PAIR_LIMBS):
        if lim == 0.0:
            continue
        if not math.isfinite(value):
            return math.nan, limbs, math.nan
        if value < best:
            best, pair = value, limbs
        ratio = min(ratio, value / lim)
    return best, pair, ratio


def judge(det_jd: float, omega_min_deg: float, mode_sign: int, limits: Limits,
          omega_deg: typing.Sequence[float] | None = None) -> tuple[Level, Reason]:
    """
    Level and reasons of one sample's indices.

    STOP when |det_jd| < det_jd_limit, Omega_min < omega_limit_deg, or det_jd's sign differs
    from the assembly mode mode_sign (+1/-1; 0 = not known yet). AC_POINT is added when Omega_min
    is ~0 while det_jd is above its limit (paper sec. 3.6). Non-finite indices are BAD_INPUT.
    With per-pair limits (limits.omega_limits_deg) the six omega_deg are required: a pair
    stops below its own limit, a pair with limit 0 is not judged.
    """
    below = warn = False
    if limits.omega_limits_deg:
        if omega_deg is None:
            raise ValueError('judge: per-pair Omega limits need the six omega_deg')
        omega_min_deg = judged_omega(omega_deg, limits)[0]
        margin = 1.0 + limits.warn_margin
        for value, lim in zip(omega_deg, limits.pair_limits):
            below |= lim > 0.0 and value < lim
            warn |= lim > 0.0 and value < margin * lim
    else:
        below = omega_min_deg < limits.omega_limit_deg
        warn = omega_min_deg < (1.0 + limits.warn_margin) * limits.omega_limit_deg
    if not (math.isfinite(det_jd) and math.isfinite(omega_min_deg)):
        return Level.STOP, Reason.BAD_INPUT
    reason = Reason.NONE
    if abs(det_jd) < limits.det_jd_limit:
        reason |= Reason.DET_BELOW_LIMIT
    if below:
        reason |= Reason.OMEGA_BELOW_LIMIT
        if omega_min_deg <= AC_OMEGA_TOL_DEG and abs(det_jd) >= limits.det_jd_limit:
            reason |= Reason.AC_POINT
    if mode_sign and det_jd != 0.0 and math.copysign(1, det_jd) != mode_sign:
        reason |= Reason.ASSEMBLY_MODE
    if reason:
        return Level.STOP, reason
    if abs(det_jd) < (1.0 + limits.warn_margin) * limits.det_jd_limit or warn:
        return Level.WARN, Reason.NONE
    return Level.OK, Reason.NONE


class StopLatch:
    """
    The stop flag: raised at start (no data yet), latched by any STOP, cleared only by reset.

    The start-up stop (NO_DATA) clears by itself on the first OK/WARN sample, because nothing has
    gone wrong yet; every stop after that stays until reset() is called while the inputs are
    fresh and the current values are safe.
    """

    def __init__(self) -> None:
        self.stopped = True
        self.latched = Reason.NO_DATA
        self._armed = False  # True once a valid sample has cleared the start-up stop

    def update(self, level: Level, reason: Reason) -> bool:
        """Feed one judged sample (or watchdog event); return the stop flag."""
        if level == Level.STOP and reason == Reason.NO_DATA and not self._armed:
            return self.stopped  # still waiting for the first complete input: not a fault
        if level == Level.STOP:
            self.stopped = True
            self.latched |= reason
            self._armed = True
        elif not self._armed:
            self.stopped = False
            self.latched = Reason.NONE
            self._armed = True
        return self.stopped

    @property
    def armed(self) -> bool:
        """Return False only during the start-up stop (nothing has gone wrong yet)."""
        return self._armed

    def restore(self, latched: Reason) -> None:
        """
        Start in the stop that a previous run latched (persisted state).

        Only reset() clears it.
        """
        self.stopped = True
        self.latched = latched | Reason.LATCHED
        self._armed = True

    def reset(self, current_level: Level | None, current_reason: Reason) -> tuple[bool, str]:
        """
        Clear a latched stop if the current state is safe; return (accepted, message).

        current_level is the level of the newest sample, None when there is no fresh sample.
        A reset only clears the flag; it never commands motion.
        """
        if current_level is None:
            return False, 'reset refused: no fresh input (stale or missing pose/joint states)'
        if current_level == Level.STOP:
            return False, f'reset refused: current values unsafe ({reason_text(current_reason)})'
        if not self.stopped:
            return True, 'not stopped; nothing to reset'
        cleared = reason_text(self.latched)
        self.clear()
        return True, f'stop cleared (was {cleared})'

    def clear(self) -> None:
        """Clear the stop unconditionally: for a caller that has checked the reset conditions."""
        self.stopped = False
        self.latched = Reason.NONE
        self._armed = True


def judged_view(ind: typing.Any, limits: Limits) -> typing.Any:
    """
    Return the index record with omega_min_deg and dominant_pair over the judged pairs only.

    The index record is a NamedTuple with omega_deg; unchanged with the scalar limit. All six
    Omega stay.
    """
    if not limits.omega_limits_deg:
        return ind
    omega_min, pair, _ = judged_omega(ind.omega_deg, limits)
    return ind._replace(omega_min_deg=omega_min, dominant_pair=pair)
