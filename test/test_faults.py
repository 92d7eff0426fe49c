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
for the poses that were sent. The bounds are held on a fake clock: a real ReplayNode applies the
fault and re-stamps the bag (as `replay` does), and each message reaches a real MonitorNode's
callback at its due time, the watchdog running every period between them (rosutil
DrivenMonitor); no scheduler is involved, so the latencies are the rules' own, exactly, and a
stop before the fault is a bug. The same cases also run through the real pipeline (replay
thread and monitor over DDS in one process, wall clock), where only what holds however late
this machine schedules the process is asserted.
"""

from __future__ import annotations

import pathlib

from pr_singularity_monitor.bagio import read_bag
from pr_singularity_monitor.faults.cases import (CASES, FAULT_START_S, FaultCase, JOINTS,
                                                 PLAY_S, POSE, PROFILES, run_case)
from pr_singularity_monitor.faults.inject import apply_faults, FaultSpecError, parse_faults
from pr_singularity_monitor.monitoring.decision import Reason
from pr_singularity_monitor.nodes.replay import ReplayNode
import pytest
from rclpy.parameter import Parameter
from rosutil import BASE_S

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


WATCHDOG_S = 0.01
"""The monitor's default watchdog_period_s: a timeout is seen at most this late."""
POSE_PERIOD_S = 1 / 120
"""TT6's mocap period: a fault on single messages shows by the window's second pose."""


def fake_clock_bound(case: FaultCase, timeout_s: float) -> float:
    """Latest stop after the fault's start on the fake clock, by the rules alone."""
    if case.reasons & Reason.STALE_INPUT:                  # a cut or a delay: the timeout
        return timeout_s + WATCHDOG_S
    return POSE_PERIOD_S + 1e-9                           # judged on the faulty message


@pytest.mark.parametrize('profile', sorted(PROFILES))
@pytest.mark.parametrize('case', CASES, ids=[c.name for c in CASES])
def test_fault_raises_the_stop_within_its_bound_on_the_fake_clock(
        driven, ros_context, case: FaultCase, profile: str) -> None:
    """
    Replay the faulted bag into the monitor's callbacks at the messages' own times.

    Both profiles of the fault table: the node's defaults (50 ms timeouts) and the relaxed one
    (0.25 s). Clear from the first sample to the fault, the stop within its bound after the
    fault's start, with its reason, latched to the end, one status per pose.
    """
    params = {'max_actuator_speed_m_s': 0.5, **PROFILES[profile]}     # not rosutil's JUMPY
    timeout = params.get('pose_timeout_s', 0.05)
    replay = ReplayNode(context=ros_context, parameter_overrides=[
        Parameter('bag', value=str(BAG)), Parameter('topics', value=f'{POSE},{JOINTS}'),
        Parameter('faults', value=case.spec), Parameter('duration_s', value=PLAY_S),
        Parameter('restamp', value=True)])
    try:
        mon = driven(**params)
        replay.restamp_base_ns = int(BASE_S * 1e9)           # the pass starts at the fake now
        series: list[tuple[float, bool]] = []                 # (fake time, stop) after each step
        tick = BASE_S + WATCHDOG_S
        poses = 0
        for m in replay.messages:
            due = BASE_S + (m.timestamp_ns - replay.t0) * 1e-9
            while tick <= due:                               # the watchdog's timer, on time
                mon.t = tick
                mon.node.on_watchdog()
                series.append((tick, mon.stop))
                tick += WATCHDOG_S
            mon.t = due
            msg = replay._restamp(m.rawdata, replay.restamped[m.topic])
            if m.topic == POSE:
                mon.node.on_pose(msg)
                poses += 1
            else:
                mon.node.on_joint_state(msg)
            series.append((due, mon.stop))
    finally:
        replay.destroy_node()
    fault = BASE_S + FAULT_START_S
    clear = next(k for k, (_, stop) in enumerate(series) if not stop)   # start-up stop gone
    before = [t for t, stop in series[clear:] if t < fault and stop]
    assert not before, f'stopped {before[0] - BASE_S:.4f} s into the pass, before the fault'
    rise = next((k for k, (t, stop) in enumerate(series) if t >= fault and stop), None)
    assert rise is not None, 'the stop never rose'
    bound, late = fake_clock_bound(case, timeout), series[rise][0] - fault
    assert late <= bound, f'stop {late:.4f} s after the fault (bound {bound} s)'
    assert all(stop for _, stop in series[rise:]), 'the stop did not stay latched'
    assert mon.node.core.latch.latched & case.reasons, repr(mon.node.core.latch.latched)
    assert len(mon.status) == poses, 'a status was lost'
    assert mon.status[-1].stop and mon.status[-1].reason & Reason.LATCHED


DELIVERY_S = 10.0
"""Bound of a stop's way through the real pipeline beside a saturated CPU (judged, published,
received by the collector in the same process): the rules' own latency is held exactly on the
fake clock above; this bound says that the stop does reach a subscriber, not how fast."""


@pytest.mark.parametrize('case', CASES, ids=[c.name for c in CASES])
def test_fault_raises_the_stop_through_the_pipeline(case: FaultCase) -> None:
    """
    The replay node's `faults` parameter through the real pipeline, on the wall clock.

    With the relaxed timeouts a stall of this process longer than 0.25 s is itself stale input
    (as designed), so a STALE_INPUT stop may come before the fault; what holds however late the
    process runs: every pose gets its status, the stop reaches the collector within DELIVERY_S
    of the first faulty message, with the case's reason or, when the process stalled, a stale
    input's (the exact reason and latency are held on the fake clock above), and it stays
    latched.
    """
    result = run_case(str(BAG), case)
    statuses = result.run.statuses
    assert len(statuses) == result.poses_sent, 'a status was lost'
    assert result.stop_rx is not None, 'the stop never rose'
    assert result.latency_s <= DELIVERY_S, f'detected after {result.latency_s:.3f} s'
    before = [s for s, t in zip(statuses, result.run.status_rx) if t < result.first_fault_sent]
    early = [s for s in before if s.stop and not s.reason & Reason.NO_DATA]
    if early:                                  # a stall before the fault: stale input only
        assert early[0].latched_reason & Reason.STALE_INPUT, early[0].reason_text
    else:
        # a stall between the fault's sending and its judging may make the faulty samples
        # themselves stale (a pose paired 1 s from its joints is rejected as stale before its
        # numbers are read): then the stop's reason is STALE_INPUT; never anything else
        assert result.stop_reason & (case.reasons | Reason.STALE_INPUT), \
            f'reason {result.stop_reason!r}'
    assert statuses[-1].stop and statuses[-1].latched_reason            # latched to the end
