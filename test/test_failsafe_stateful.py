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
Stateful property test of the monitor node over input sequences (hypothesis state machines).

The rules drive a real MonitorNode through its callbacks on a fake clock: valid safe and unsafe
samples on each stream, NaN and garbage, frozen / backward / future / old stamps, gaps, steady
delays, resets, accept_assembly_mode and restarts (a new node on the same state file).

The oracle is written from the rules of docs/fail-safety.md, not from the node's helpers; it
uses the kinematics core only to know which of its poses are safe. Invariant after every step:
the stop is False only if a reset was accepted after the last stop condition and the newest
sample of each required stream was accepted, fresh and safe. A liveness rule checks that a
clean stream does let a reset through. FUZZ_SCALE (default 1; `make fuzz` sets 10) multiplies
the number of sequences.
"""

from __future__ import annotations

import json
import math
import os
import tempfile

from hypothesis import HealthCheck, settings
from hypothesis import strategies as st
from hypothesis.stateful import invariant, rule, RuleBasedStateMachine
import numpy as np
from pr_singularity_monitor.kinematics import Robot
import pytest
import rclpy
from rclpy.context import Context
from rosutil import array_h, DrivenMonitor

ROBOT = Robot.default()
MEMBERS = {
    'safe_a': np.array([0.1, 0.7, 0.0, 0.0]),
    'safe_b': np.array([0.0, 0.7, 0.0, 0.0]),
    'unsafe': np.array([0.087, 0.705, math.radians(-3.93), math.radians(3.38)]),
}
Q = {name: ROBOT.inverse(x)[0] for name, x in MEMBERS.items()}


def _safe(x: np.ndarray) -> bool:
    ind = ROBOT.indices(x)
    return bool(abs(ind.det_jd[0]) >= 0.015 and ind.omega_min_deg[0] >= 1.8
                and ROBOT.reachable(x)[0])


SAFE = {name: _safe(x) for name, x in MEMBERS.items()}
assert SAFE == {'safe_a': True, 'safe_b': True, 'unsafe': False}

# Thresholds half a millisecond off the integer-millisecond clock: no sample lands on one.
TIMEOUT_MS, WINDOW_MS, MAX_AGE_MS, SKEW_MS, FUTURE_MS = 50.5, 200.5, 100.5, 50.5, 100.5
PARAMS = {'pose_timeout_s': TIMEOUT_MS / 1000, 'joint_state_timeout_s': TIMEOUT_MS / 1000,
          'reset_window_s': WINDOW_MS / 1000, 'max_sample_age_s': MAX_AGE_MS / 1000,
          'max_stamp_skew_s': SKEW_MS / 1000, 'max_future_s': FUTURE_MS / 1000,
          'initial_pose': [float(v) for v in MEMBERS['safe_a']],
          'max_actuator_speed_m_s': 0.5}
SPEED_M_PER_MS, STEP_NOISE_M, STEP_CAP_M, MOVED_AFTER = 0.5 / 1000, 0.001, 0.02, 3
"""The glitch rule: a joint step from the last accepted joint state larger than min(speed * dt,
20 mm) + 1 mm is BAD_INPUT (dt from the stamps, or from receipt times after a re-base); three
such steps in a row that agree with each other are a move while unobserved: the branch is
dropped and they are the new reference (docs/fail-safety.md)."""
BAND_M = (0.5 * 0.45, 1.5 * 1.10)
"""Lengths outside half the shortest and 1.5 times the longest stroke end are BAD_INPUT."""
SEEDS_AT = 'safe_a'
"""pose_source encoders: initial_pose, where an unambiguous seed is possible (the other real
forward-kinematics solutions of its lengths are more than 4 branch tolerances away)."""
BASE_MS = 1_000_000
# Stamps: joint states at 4k+1 ms, poses at 4k ms, so a pose is never equally far from two
# joint states (the pairing is unambiguous).
RESIDUE = {'joint': 1, 'pose': 0}
SCALE = int(os.environ.get('FUZZ_SCALE', '1'))
STEPS = 16


class OracleStream:
    def __init__(self) -> None:
        self.last_stamp: int | None = None
        self.first_rx: int | None = None
        self.last_accepted_rx: int | None = None
        self.clean_since: int | None = None
        self.clean_count = 0          # clean samples since clean_since
        self.newest_ok = False


class MonitorSequences(RuleBasedStateMachine):
    """Sequences for one pose_source; subclasses set SOURCE."""

    SOURCE = 'both'
    CORE = 'compiled'             # the node's per-sample arithmetic (parameter core)
    PROFILE: dict = {}            # extra parameters of the input profile under test
    REJECTED_GARBAGE = ('nan', 'zero_quat')   # garbage refused before the pose is judged
    context: Context | None = None

    def __init__(self) -> None:
        super().__init__()
        # State files in memory where the machine has it: fsync of each latch change is the
        # product's behaviour, but on a disk it would cost more than the rest of a sequence.
        self.dir = tempfile.TemporaryDirectory(
            dir='/dev/shm' if os.path.isdir('/dev/shm') else None)
        self.t = BASE_MS
        self.monitor = self._start()
        self.pending = False          # a stop condition since the last accepted reset
        self.armed = False            # the start-up stop is over (a first clear or a real stop)
        self.streams = {'pose': OracleStream(), 'joint': OracleStream()}
        self.joint_history: list[tuple[int, str]] = []
        self.delay = {'pose': 0, 'joint': 0}      # steady delay of each stream's stamps (ms)
        # Joint states are judged (encoder-tracked pose) once a branch is known: after the
        # first usable mocap pose with both; with encoders once seeded unambiguously (a joint
        # state at initial_pose or at the restored branch), and again after every unsafe
        # encoder pose (the branch's identity is unverified near a singularity).
        self.branch_known = False
        self.restored_member: str | None = None
        self.identity_lost = False    # encoders: only accept_assembly_mode seeds again
        self.last_joint: tuple[int, int, np.ndarray] | None = None   # (stamp, rx, q) accepted
        self.rebased = False          # joint stamps re-based since: dt from receipt times
        self.unseen: tuple[int, np.ndarray, int] | None = None       # too-large steps in a row
        self.clock_zero = False       # sim time before /clock: the node clock reads 0

    # --- plumbing ---------------------------------------------------------------------------

    def _start(self) -> DrivenMonitor:
        params = {**PARAMS, **self.PROFILE, 'pose_source': self.SOURCE, 'core': self.CORE,
                  'state_file': os.path.join(self.dir.name, 'state.json')}
        return DrivenMonitor(self.context, params, t=self.t / 1000, record=False)

    def _send_joints(self, q: list, stamp_s: float, names: list) -> None:
        self.monitor.joints(q, stamp_s, names=names)

    def _send_pose(self, x: np.ndarray, stamp_s: float, kwargs: dict,
                   garbage: str | None) -> None:
        self.monitor.pose(x, stamp_s, **kwargs)

    def teardown(self) -> None:
        self.monitor.destroy()
        self.dir.cleanup()

    @property
    def required(self) -> tuple[str, ...]:
        return ('joint',) if self.SOURCE == 'encoders' else ('pose', 'joint')

    def _stamp(self, stream: str, kind: str, k: int) -> int:
        """
        Return a stamp (ms) of the kind asked for, on the stream's residue.

        `fresh` and `jitter` ones carry the stream's steady delay.
        """
        r = RESIDUE[stream]
        last = self.streams[stream].last_stamp
        now = self.t - self.delay[stream]
        if kind == 'frozen' and last is not None:
            return last
        if kind == 'backwards' and last is not None:
            return last - 4 * (25 + k % 200)
        if kind == 'future':
            return 4 * ((self.t + 152 + 4 * (k % 200)) // 4) + r
        if kind == 'old':
            return 4 * ((now - 152 - 4 * (k % 200)) // 4) + r
        if kind == 'jitter':
            return 4 * ((now - 4 * (k % 5) - r) // 4) + r
        return 4 * ((now - r) // 4) + r

    def _tick(self, dt: int) -> None:
        """Let dt ms pass; the watchdog runs as its timer would."""
        self.t += dt
        self.monitor.t = self.t / 1000
        self.monitor.node.on_watchdog()
        for name in self.required:
            s = self.streams[name]
            ref = s.last_accepted_rx if s.last_accepted_rx is not None else s.first_rx
            if ref is not None and self.t - ref > TIMEOUT_MS:
                self._condition(name)

    def _condition(self, stream: str) -> None:
        """
        Record a stop condition on a stream.

        The newest sample is not ok, the clean run breaks.
        """
        s = self.streams[stream]
        s.newest_ok = False
        s.clean_since = None
        self.pending = True
        self.armed = True

    def _stamp_ok(self, stream: str, stamp: int) -> bool:
        """README rules: frozen / backwards (stream re-based) / future / too old."""
        s = self.streams[stream]
        if s.last_stamp is not None and stamp == s.last_stamp:
            return False
        if s.last_stamp is not None and stamp < s.last_stamp:
            s.last_stamp = stamp
            if stream == 'joint':
                self.joint_history.clear()
                self.rebased = True               # lengths still comparable, stamps not
            return False
        if stamp > self.t + FUTURE_MS:
            return False
        s.last_stamp = stamp
        return not self.t - stamp > MAX_AGE_MS

    def _ok(self, stream: str) -> None:
        s = self.streams[stream]
        s.newest_ok = True
        s.last_accepted_rx = self.t
        self._clean(s)

    def _clean(self, s: OracleStream) -> None:
        """One more clean sample in the stream's clean run (a new run starts now if broken)."""
        if s.clean_since is None:
            s.clean_since, s.clean_count = self.t, 0
        s.clean_count += 1

    def _no_data(self, stream: str) -> None:
        """
        Record a sample that cannot be judged (NO_DATA).

        The newest is not ok, the clean run breaks, a stop condition once the start-up stop
        is over.
        """
        s = self.streams[stream]
        s.newest_ok = False
        s.clean_since = None
        if self.armed:
            self.pending = True

    def _set_clock(self) -> None:
        self.monitor.t = self.t / 1000
        self.monitor.node_offset = -self.monitor.t if self.clock_zero else 0.0

    def _received(self, stream: str) -> None:
        if self.streams[stream].first_rx is None:
            self.streams[stream].first_rx = self.t

    # --- rules: joint states ----------------------------------------------------------------

    @rule(member=st.sampled_from(sorted(MEMBERS)), kind=st.sampled_from(
        ['fresh'] * 6 + ['jitter', 'frozen', 'backwards', 'future', 'old']),
        k=st.integers(0, 10_000),
        garbage=st.sampled_from([None] * 6 + ['nan', 'negative', 'missing', 'extra', 'float']),
        value=st.floats(allow_nan=True, allow_infinity=True, allow_subnormal=True))
    def joint_state(self, member: str, kind: str, k: int, garbage: str | None,
                    value: float = 0.0) -> None:
        self._tick(4)
        stamp = self._stamp('joint', kind, k)
        q = list(Q[member])
        names = ['q13', 'q23', 'q33', 'q42']
        if garbage == 'nan':
            q[k % 4] = math.nan
        elif garbage == 'negative':
            q[k % 4] = -0.5
        elif garbage == 'missing':
            names, q = names[:3], q[:3]
        elif garbage == 'extra':                       # ROS convention: other joints ride along
            names, q = names + ['knee_flexion'], q + [0.3]
        elif garbage == 'float':
            # the whole float64 range outside the lengths an actuator can have (+-1e308,
            # subnormals, -0.0, inf, NaN); plausible values are the glitch rule's
            q[k % 4] = value if not BAND_M[0] <= value <= BAND_M[1] else 1e308
        self._set_clock()
        self._send_joints(q, stamp / 1000, names)
        self._joint_outcome(member, stamp, garbage not in (None, 'extra'))

    @staticmethod
    def _allowed(dt_ms: int) -> float:
        return min(SPEED_M_PER_MS * max(dt_ms, 0), STEP_CAP_M) + STEP_NOISE_M

    def _joint_outcome(self, member: str | None, stamp: int, bad_content: bool,
                       q: np.ndarray | None = None) -> None:
        """Apply what the rules make of a joint state of member's lengths (or of q, a glitch)."""
        q = Q[member] if q is None else q
        self._received('joint')
        if self.clock_zero:
            self._no_data('joint')                   # not judged, stamp not remembered
            return
        if not self._stamp_ok('joint', stamp) or bad_content:
            self._condition('joint')
            return
        if self.last_joint is not None:
            last_stamp, last_rx, last_q = self.last_joint
            dt = self.t - last_rx if self.rebased else stamp - last_stamp
            if float(np.max(np.abs(q - last_q))) > self._allowed(dt):
                run = self.unseen
                if run is not None and float(np.max(np.abs(q - run[1]))) <= self._allowed(
                        self.t - run[0]):
                    self.unseen = (self.t, q, run[2] + 1)
                else:
                    self.unseen = (self.t, q, 1)
                if self.unseen[2] >= MOVED_AFTER:       # moved unobserved: a new reference
                    self.last_joint, self.rebased, self.unseen = (stamp, self.t, q), False, None
                    self.branch_known = False
                    self.identity_lost = self.identity_lost or self.SOURCE == 'encoders'
                self._condition('joint')             # a glitch: rejected, the branch stays
                return
        self.last_joint, self.rebased, self.unseen = (stamp, self.t, q), False, None
        assert member is not None, 'a glitch can never be accepted'
        self.joint_history.append((stamp, member))
        if self.SOURCE == 'mocap':
            self._ok('joint')                       # accepted; only the mocap pose is judged
        elif self.SOURCE == 'encoders':
            if (not self.branch_known and not self.identity_lost
                    and member in (SEEDS_AT, self.restored_member)):
                self.branch_known = True             # seeded unambiguously
                self.restored_member = None
            if not self.branch_known:
                self._condition('joint')             # branch unknown
            elif not SAFE[member]:
                self.branch_known, self.identity_lost = False, True   # near a singularity
                self._condition('joint')
            else:
                self._ok('joint')
        elif not self.branch_known:                 # unjudged: holds the start-up stop only
            s = self.streams['joint']
            s.newest_ok, s.clean_since, s.last_accepted_rx = False, None, self.t
        elif SAFE[member]:
            self._ok('joint')
        else:
            self._condition('joint')

    @rule(k=st.integers(0, 10_000))
    def joint_glitch(self, k: int) -> None:
        """
        Send one plausible joint state 0.3 m off the last accepted one on one actuator.

        A second publisher, a bit error; more than the largest step allowed, whatever the time
        since: rejected; three in a row are a move while unobserved.
        """
        self._tick(4)
        if self.last_joint is None or self.clock_zero:
            return
        stamp = self._stamp('joint', 'fresh', k)
        q = np.array(self.last_joint[2], dtype=float)
        q[k % 4] += 0.3
        self._set_clock()
        self._send_joints(list(q), stamp / 1000, ['q13', 'q23', 'q33', 'q42'])
        inside = bool(np.all((BAND_M[0] <= q) & (q <= BAND_M[1])))
        self._joint_outcome(None, stamp, not inside, q=q)

    # --- rules: poses -----------------------------------------------------------------------

    @rule(member=st.sampled_from(sorted(MEMBERS)), kind=st.sampled_from(
        ['fresh'] * 6 + ['jitter', 'frozen', 'backwards', 'future', 'old']),
        k=st.integers(0, 10_000),
        garbage=st.sampled_from([None] * 6 + ['nan', 'off_model', 'y_offset', 'zero_quat']))
    def pose(self, member: str, kind: str, k: int, garbage: str | None) -> None:
        self._tick(4)
        stamp = self._stamp('pose', kind, k)
        x = MEMBERS[member]
        kwargs: dict = {}
        if garbage == 'nan':
            kwargs['quat'] = (math.nan, 0.0, 0.0, 1.0)
        elif garbage == 'zero_quat':
            kwargs['quat'] = (0.0, 0.0, 0.0, 0.0)
        elif garbage == 'off_model':
            kwargs['quat'] = (math.sin(0.1), 0.0, 0.0, math.cos(0.1))   # 11.5 deg about x
        elif garbage == 'y_offset':
            kwargs['y'] = 0.05
        self._set_clock()
        self._send_pose(x, stamp / 1000, kwargs, garbage)
        if self.SOURCE == 'encoders':
            return                                        # not an input of this source
        self._received('pose')
        if self.clock_zero:
            self._no_data('pose')                         # not judged, stamp not remembered
            return
        if not self._stamp_ok('pose', stamp):
            self._condition('pose')
            return
        if not self.joint_history:
            if garbage in self.REJECTED_GARBAGE:
                self._condition('pose')                  # rejected (content): no refresh
                return
            # Accepted (it refreshes the pose stream) and judged without a partner: NO_DATA,
            # a stop condition once the start-up stop is over; unsafe or off-model as well, a
            # stop condition at any time.
            self.streams['pose'].last_accepted_rx = self.t
            if garbage is not None or not SAFE[member]:
                self._condition('pose')
                return
            self._no_data('pose')
            return
        paired_stamp, paired = min(self.joint_history, key=lambda e: abs(e[0] - stamp))
        newest_stamp = self.joint_history[-1][0]
        if abs(paired_stamp - stamp) > SKEW_MS or newest_stamp - stamp > SKEW_MS:
            self._condition('pose')
            return
        if (garbage not in ('nan', 'zero_quat', 'off_model', 'y_offset') and paired == member
                and not self.branch_known):
            # This pose defines the branch; the newest joint state, if it is the paired one,
            # is judged now (its encoder pose is the pose's own member).
            self.branch_known = True
            if self.SOURCE == 'both' and paired_stamp == newest_stamp:
                if SAFE[paired]:
                    s = self.streams['joint']
                    s.newest_ok = True
                    self._clean(s)
                else:
                    self._condition('joint')
        if garbage is not None or paired != member or not SAFE[member]:
            self._condition('pose')
            return
        self._ok('pose')

    # --- rules: time, services, restarts ----------------------------------------------------

    @rule(dt=st.one_of(st.integers(1, 20), st.integers(21, 300)))
    def advance(self, dt: int) -> None:
        self._tick(dt)

    @rule(zero=st.sampled_from([False, False, True]))
    def node_clock(self, zero: bool) -> None:
        """
        Make the node clock (use_sim_time) read 0 or run.

        It reads 0 with no /clock yet, or a sim clock gone back to 0. The steady clock,
        timeouts and the watchdog go on either way.
        """
        self.clock_zero = zero

    @rule(stream=st.sampled_from(['pose', 'joint']), delay=st.sampled_from([0, 0, 0, 152, 500]))
    def steady_delay(self, stream: str, delay: int) -> None:
        """From now on the stream's stamps lag by delay ms (network buffering, a slow driver)."""
        self.delay[stream] = delay

    def _reset_allowed(self) -> bool:
        for name in self.required:
            s = self.streams[name]
            if s.last_accepted_rx is None or self.t - s.last_accepted_rx > TIMEOUT_MS:
                return False
            if s.clean_since is None or self.t - s.clean_since < WINDOW_MS:
                return False
            if s.clean_count < 3:                   # two input periods at least
                return False
        return True

    @rule(action=st.sampled_from(['reset'] * 5 + ['accept_assembly_mode'] * 2 + ['restart'] * 2
                                 + ['clean_then_reset'] * 2))
    def service(self, action: str) -> None:
        """
        Ask for a service action: resets are common, restarts and long clean runs rarer.

        Each of the rarer ones costs a node or 60 callbacks.
        """
        getattr(self, action)()

    def reset(self) -> None:
        response = self.monitor.reset()
        if response.success:
            assert self._reset_allowed(), f'reset accepted against the rules: {response.message}'
            self.pending = False

    def accept_assembly_mode(self) -> None:
        before = self.monitor.stop
        if self.monitor.accept_assembly_mode().success:
            if self.SOURCE == 'encoders':           # only a seed at initial_pose relearns
                assert self.joint_history and self.joint_history[-1][1] == SEEDS_AT
            self.branch_known, self.identity_lost = True, False
        assert self.monitor.stop == before, 'accept_assembly_mode changed the stop flag'

    def restart(self) -> None:
        """
        End the process and start a new node on the same state file.

        A crash and respawn is the same: the file was written at each change.
        """
        self.monitor.destroy()
        self.monitor = self._start()
        for name in self.streams:
            self.streams[name] = OracleStream()
        self.joint_history.clear()
        self.last_joint, self.rebased, self.unseen = None, False, None
        self.armed = self.pending
        # a latched state file holds the branch (written with every change); a clean one not
        if self.SOURCE == 'encoders':
            # a seed candidate only: the member whose pose the file holds, if latched
            self.branch_known, self.restored_member = False, self._saved_member()
        else:
            self.branch_known = self.pending and self.branch_known
        assert self.monitor.stop

    def _saved_member(self) -> str | None:
        """Return the member at the branch pose of the state file, when it holds a latched stop."""
        try:
            with open(os.path.join(self.dir.name, 'state.json'), encoding='utf-8') as f:
                saved = json.load(f)
        except FileNotFoundError:
            return None
        if not (saved['stopped'] and saved['armed']) or saved['branch_pose'] is None:
            return None
        for name, x in MEMBERS.items():
            if np.allclose(saved['branch_pose'], x, atol=1e-6):
                return name
        raise AssertionError(f"state file branch {saved['branch_pose']} is no member's pose")

    def clean_then_reset(self) -> None:
        """
        Send 240 ms of valid safe samples on every stream, then a reset.

        Each stream's samples carry its current steady delay; the reset is accepted exactly
        when the rules allow it (liveness as well as safety).
        """
        for _ in range(30):
            self.joint_state('safe_a', 'fresh', 0, None)
            if self.SOURCE != 'encoders':
                self.pose('safe_a', 'fresh', 0, None)
            else:
                self._tick(4)
            self.stop_is_false_only_when_safe()
        allowed = self._reset_allowed()
        response = self.monitor.reset()
        assert response.success == allowed, (allowed, response.message)
        if allowed:
            assert not self.monitor.stop
            self.pending = False
            self.armed = True

    # --- the invariant ----------------------------------------------------------------------

    @invariant()
    def stop_is_false_only_when_safe(self) -> None:
        if self.monitor.stop:
            return
        self.armed = True
        assert not self.pending, 'stop reads False after a stop condition without a reset'
        for name in self.required:
            s = self.streams[name]
            assert s.newest_ok, f'stop reads False while the newest {name} sample is not ok'
            assert s.last_accepted_rx is not None and self.t - s.last_accepted_rx <= TIMEOUT_MS, \
                f'stop reads False while the {name} stream is not fresh'
        published = self.monitor.stops
        assert not published or published[-1] is False


class Pr4dofSequences(MonitorSequences):
    """
    Run the same sequences through the builders' topics; the oracle is unchanged.

    The topics: input_profile pr4dof, PRArrayH on x_mocap_sync and joint_position. Their
    messages carry robot coordinates and four lengths by position, so every kind of garbage
    becomes a non-finite value (a missing joint: no fourth length) and extra joints cannot
    ride along. The frozen-value rule is off here (these members repeat exactly);
    test_pr4dof_profile holds it.
    """

    PROFILE = {'input_profile': 'pr4dof', 'max_repeated_poses': 0}
    REJECTED_GARBAGE = ('nan', 'off_model', 'y_offset', 'zero_quat')   # all: a NaN coordinate

    def _send_joints(self, q: list, stamp_s: float, names: list) -> None:
        values = list(q[:4]) if 'q42' in names else [*q[:3], math.nan]
        self.monitor.node.pr4dof.on_joint_position(array_h(values, stamp_s))

    def _send_pose(self, x: np.ndarray, stamp_s: float, kwargs: dict,
                   garbage: str | None) -> None:
        values = [float(v) for v in x]
        if garbage is not None:
            values[1] = math.nan
        self.monitor.node.pr4dof.on_sync_pose(array_h(values, stamp_s))


@pytest.fixture(scope='module')
def shared_context():
    context = Context()
    rclpy.init(context=context)
    yield context
    context.try_shutdown()


CORE_SHARE = {'compiled': 1.0, 'python': 0.25}
"""Both cores run every sequence kind; the compiled one (the default) the full count, the Python
reference a quarter of it (test_core_equivalence holds the two cores' numbers together)."""


@pytest.mark.parametrize('core', list(CORE_SHARE))
@pytest.mark.parametrize(('source', 'examples', 'base'), [
    ('both', 600, MonitorSequences), ('mocap', 300, MonitorSequences),
    ('encoders', 300, MonitorSequences), ('both', 300, Pr4dofSequences)])
def test_stop_never_reads_false_without_cause(shared_context, source: str, examples: int,
                                              base: type, core: str) -> None:
    machine = type(f'{base.__name__}_{source}_{core}', (base,),
                   {'SOURCE': source, 'CORE': core, 'context': shared_context})
    machine.TestCase.settings = settings(
        max_examples=max(1, int(examples * CORE_SHARE[core])) * SCALE, stateful_step_count=STEPS,
        deadline=None,
        suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much],
        derandomize=SCALE == 1)
    machine.TestCase().runTest()
