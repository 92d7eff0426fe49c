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
The fault-injection scenarios: what is injected, what the monitor must do and how fast.

What is injected into a replay, what the monitor must do and within what time. Shared by the
tests (which assert them) and the benchmark (which reports the measured detection latency).
"""

from __future__ import annotations

import typing

from ..monitoring.decision import Reason
from ..nodes.pipeline import PipelineRun, replay_through_monitor

POSE = '/mocap/platform/pose'
JOINTS = '/joint_states'
FAULT_START_S = 2.0
PLAY_S = 3.5
TIMEOUT_S = 0.25
MONITOR_PARAMS = {'pose_timeout_s': TIMEOUT_S, 'joint_state_timeout_s': TIMEOUT_S,
                  'max_sample_age_s': TIMEOUT_S, 'max_stamp_skew_s': TIMEOUT_S}
"""Timeouts well above this machine's measured scheduling stalls (up to ~60 ms idle, more under
load), below the 0.5 s cuts injected. The tests assert the bounds with these."""
PROFILES = {'default': {}, 'relaxed': MONITOR_PARAMS}
"""Monitor parameters of the fault table: the node's defaults (50 ms timeouts, 0.1 s sample
age) and the relaxed ones above."""
SLACK_S = 0.1
"""Allowance for scheduling on this shared machine in every bound."""


class FaultCase(typing.NamedTuple):
    name: str
    spec: str                  # replay `faults` parameter
    reasons: Reason            # at least one of these must be set on the stop
    bound_s: float             # detection latency bound (s)
    what: str


CASES: tuple[FaultCase, ...] = (
    FaultCase('mocap cut 0.5 s', f'drop:{POSE}:{FAULT_START_S}:0.5', Reason.STALE_INPUT,
              TIMEOUT_S + 0.01 + SLACK_S,
              'stale input: stop within pose_timeout + watchdog period'),
    FaultCase('encoder cut 0.5 s', f'drop:{JOINTS}:{FAULT_START_S}:0.5',
              Reason.STALE_INPUT | Reason.BAD_INPUT, TIMEOUT_S + 0.01 + SLACK_S,
              'stale joint states (or pose/joint stamps too far apart)'),
    FaultCase('mocap delayed 0.4 s', f'delay:{POSE}:{FAULT_START_S}:0.4',
              Reason.STALE_INPUT | Reason.BAD_INPUT, TIMEOUT_S + 0.01 + SLACK_S,
              'silence then late poses: stale, then stamps too far from the encoders'),
    FaultCase('mocap duplicated', f'duplicate:{POSE}:{FAULT_START_S}:0.05', Reason.BAD_INPUT,
              SLACK_S, 'a repeated stamp is frozen input'),
    FaultCase('mocap reordered', f'reorder:{POSE}:{FAULT_START_S}:0.05', Reason.BAD_INPUT,
              SLACK_S, 'a stamp going backwards'),
    FaultCase('mocap frozen', f'freeze:{POSE}:{FAULT_START_S}:0.1', Reason.BAD_INPUT,
              SLACK_S, 'the same message repeated'),
    FaultCase('mocap NaN', f'nan:{POSE}:{FAULT_START_S}:0.02', Reason.BAD_INPUT, SLACK_S,
              'NaN in the pose'),
    FaultCase('encoder NaN', f'nan:{JOINTS}:{FAULT_START_S}:0.02', Reason.BAD_INPUT, SLACK_S,
              'NaN in the joint state'),
)


class FaultResult(typing.NamedTuple):
    case: FaultCase
    run: PipelineRun
    poses_sent: int
    first_fault_sent: float | None   # monotonic send time of the first message in the window
    stop_rx: float | None            # monotonic receipt of the first stop after the fault
    latency_s: float | None
    stop_reason: Reason


def run_case(bag: str, case: FaultCase,
             params: dict[str, typing.Any] | None = None) -> FaultResult:
    """Replay PLAY_S seconds of a safe bag with the fault; measure when the stop rose."""
    run = replay_through_monitor(bag, monitor_params=MONITOR_PARAMS if params is None else params,
                                 topics=(POSE, JOINTS), faults=case.spec, duration_s=PLAY_S)
    t0 = run.sent[0][1].timestamp_ns if run.sent else 0
    topic = case.spec.split(':')[1]
    fault_ns = t0 + int(FAULT_START_S * 1e9)
    window = [t for t, m in run.sent if m.timestamp_ns >= fault_ns]
    if case.spec.startswith('drop'):
        before = [t for t, m in run.sent if m.topic == topic and m.timestamp_ns < fault_ns]
        first_fault = before[-1] if before else None
    else:
        first_fault = window[0] if window else None
    stop_rx = None
    if first_fault is not None:
        stop_rx = next((t for t, v in run.stops if v and t >= first_fault), None)
    latency = None if stop_rx is None or first_fault is None else stop_rx - first_fault
    reason = Reason.NONE
    if stop_rx is not None:
        later = [s for s, t in zip(run.statuses, run.status_rx) if s.stop and t >= first_fault]
        for s in later[:5]:
            reason |= Reason(s.latched_reason)
    poses = sum(1 for _, m in run.sent if m.topic == POSE)
    return FaultResult(case, run, poses, first_fault, stop_rx, latency, reason)
