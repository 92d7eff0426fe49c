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

"""The stop decision: judge(), the latch and its reset, the limits' validation."""

from __future__ import annotations

import math

from pr_singularity_monitor.monitoring.decision import (judge, Level, Limits, LimitsError, Reason,
                                                        reason_text, StopLatch)
from pr_singularity_monitor_msgs.msg import SingularityStatus
import pytest

LIM = Limits(det_jd_limit=0.015, omega_limit_deg=1.8, warn_margin=0.2)


def test_flags_equal_the_message_constants() -> None:
    for flag in Reason:
        assert getattr(SingularityStatus, f'REASON_{flag.name}') == flag.value
    for level in Level:
        assert getattr(SingularityStatus, f'LEVEL_{level.name}') == level.value


@pytest.mark.parametrize(('det', 'omega', 'mode', 'level', 'reason'), [
    (0.030, 3.0, 0, Level.OK, Reason.NONE),
    (0.017, 3.0, 1, Level.WARN, Reason.NONE),
    (0.030, 2.0, 1, Level.WARN, Reason.NONE),
    (0.0149, 3.0, 1, Level.STOP, Reason.DET_BELOW_LIMIT),
    (-0.0149, 3.0, 0, Level.STOP, Reason.DET_BELOW_LIMIT),
    (0.030, 1.79, 1, Level.STOP, Reason.OMEGA_BELOW_LIMIT),
    (0.030, 0.05, 1, Level.STOP, Reason.OMEGA_BELOW_LIMIT | Reason.AC_POINT),
    (0.010, 0.05, 1, Level.STOP, Reason.OMEGA_BELOW_LIMIT | Reason.DET_BELOW_LIMIT),
    (-0.030, 3.0, 1, Level.STOP, Reason.ASSEMBLY_MODE),
    (0.030, 3.0, -1, Level.STOP, Reason.ASSEMBLY_MODE),
    (math.nan, 3.0, 1, Level.STOP, Reason.BAD_INPUT),
    (0.03, math.inf, 1, Level.STOP, Reason.BAD_INPUT),
])
def test_judge(det: float, omega: float, mode: int, level: Level, reason: Reason) -> None:
    assert judge(det, omega, mode, LIM) == (level, reason)


def test_exactly_at_the_limit_is_not_below() -> None:
    assert judge(0.015, 1.8, 1, Limits(warn_margin=0.0)) == (Level.OK, Reason.NONE)


def test_latch_start_up_trip_and_reset() -> None:
    latch = StopLatch()
    assert latch.stopped and latch.latched == Reason.NO_DATA
    assert latch.update(Level.STOP, Reason.NO_DATA) is True       # waiting: not a fault
    assert latch.update(Level.OK, Reason.NONE) is False           # start-up stop clears
    assert latch.update(Level.WARN, Reason.NONE) is False
    assert latch.update(Level.STOP, Reason.DET_BELOW_LIMIT) is True
    assert latch.update(Level.OK, Reason.NONE) is True            # latched after recovery
    ok, msg = latch.reset(Level.STOP, Reason.OMEGA_BELOW_LIMIT)
    assert not ok and 'unsafe' in msg and latch.stopped
    ok, msg = latch.reset(None, Reason.NONE)
    assert not ok and 'no fresh input' in msg and latch.stopped
    ok, msg = latch.reset(Level.OK, Reason.NONE)
    assert ok and 'DET_BELOW_LIMIT' in msg and not latch.stopped
    assert latch.update(Level.STOP, Reason.NO_DATA) is True       # after arming, it latches


def test_first_sample_unsafe_latches() -> None:
    latch = StopLatch()
    latch.update(Level.STOP, Reason.BAD_INPUT)
    assert latch.update(Level.OK, Reason.NONE) is True


def test_reason_text() -> None:
    assert reason_text(Reason.NONE) == 'NONE'
    assert (reason_text(Reason.DET_BELOW_LIMIT | Reason.STALE_INPUT)
            == 'DET_BELOW_LIMIT|STALE_INPUT')


@pytest.mark.parametrize('kwargs', [
    {'det_jd_limit': math.nan}, {'det_jd_limit': 0.0}, {'det_jd_limit': 1.5},
    {'omega_limit_deg': -1.0}, {'omega_limit_deg': 95.0}, {'warn_margin': -0.1},
    {'omega_limit_deg': '1.8'},
])
def test_bad_limits_are_refused(kwargs: dict) -> None:
    with pytest.raises(LimitsError):
        Limits(**kwargs)
