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
Fault injection on a shipped (SYNTHETIC) bag.

Every fault raises the stop, with the expected reason, within its bound, and no status is lost
for the poses that were sent.
"""

from __future__ import annotations

import pathlib

from pr_singularity_monitor.bagio import read_bag
from pr_singularity_monitor.faults.cases import CASES, FaultCase, run_case
from pr_singularity_monitor.faults.inject import apply_faults, FaultSpecError, parse_faults
from pr_singularity_monitor.monitoring.decision import Reason
import pytest

BAG = pathlib.Path(__file__).resolve().parent.parent / 'bags' / 'TT6'     # safe and complete


def test_parse_faults() -> None:
    faults = parse_faults('nan:/a:1.5:0.1; drop:/b:0:2')
    assert [(f.kind, f.topic, f.start_s, f.duration_s) for f in faults] == [
        ('nan', '/a', 1.5, 0.1), ('drop', '/b', 0.0, 2.0)]
    for bad in ('boom:/a:1:1', 'drop:/a:1', 'drop:/a:x:1', 'drop:/a:1:0'):
        with pytest.raises(FaultSpecError):
            parse_faults(bad)


def test_apply_faults_on_messages() -> None:
    messages = read_bag(BAG, ['/mocap/platform/pose']).messages[:50]
    t0 = messages[0].timestamp_ns
    period = messages[1].timestamp_ns - t0
    window = f'/mocap/platform/pose:{10 * period / 1e9}:{4 * period / 1e9}'
    assert len(apply_faults(messages, parse_faults(f'drop:{window}'))) == 46
    dup = apply_faults(messages, parse_faults(f'duplicate:{window}'))
    assert len(dup) == 54 and dup[11].rawdata == dup[10].rawdata
    frozen = apply_faults(messages, parse_faults(f'freeze:{window}'))
    assert frozen[11].rawdata == frozen[10].rawdata
    assert frozen[11].timestamp_ns > frozen[10].timestamp_ns
    swapped = apply_faults(messages, parse_faults(f'reorder:{window}'))
    assert swapped[10].rawdata == messages[11].rawdata
    assert swapped[11].rawdata == messages[10].rawdata
    delayed = apply_faults(messages, parse_faults(f'delay:{window}'))
    late = [m for m in delayed if m.rawdata in {x.rawdata for x in messages[10:14]}]
    assert len(late) == 4 and {m.timestamp_ns for m in late} == {t0 + 14 * period}
    with pytest.raises(FaultSpecError, match='matches no message'):
        apply_faults(messages, parse_faults('drop:/none:0:1'))


@pytest.mark.parametrize('case', CASES, ids=[c.name for c in CASES])
def test_fault_raises_the_stop_in_time(case: FaultCase) -> None:
    result = run_case(str(BAG), case)
    statuses = result.run.statuses
    assert len(statuses) == result.poses_sent, 'a status was lost'
    before = [s for s, t in zip(statuses, result.run.status_rx) if t < result.first_fault_sent]
    early = [s.reason_text for s in before if s.stop][-1:]
    assert before and not before[-1].stop, f'stopped before the fault: {early}'
    assert result.stop_rx is not None, 'the stop never rose'
    assert result.latency_s <= case.bound_s, f'detected after {result.latency_s:.3f} s'
    assert result.stop_reason & case.reasons, f'reason {result.stop_reason!r}'
    assert statuses[-1].stop and statuses[-1].reason & Reason.LATCHED
