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
The monitor's per-sample state machine, pure.

One call per joint state, pose, watchdog tick, reset or accept_assembly_mode, with the two
clocks passed in. The ROS node only converts messages and publishes what this returns; the
rules are written out in docs/fail-safety.md.

Clocks: `now_node` (s) is the node clock (/clock under use_sim_time) that input stamps are
judged against (future, age); `now_steady` (s) is a monotonic clock for receipt times, timeouts
and the reset window, so that a paused /clock cannot hide silent inputs.
"""

from __future__ import annotations

import dataclasses
import math
import operator
import typing

from .approach import relative_indices
from .arithmetic import arithmetic
from .config import CoreConfig
from .decision import judge, judged_omega, judged_view, Level, Reason, reason_text, StopLatch
from .floats import Pose, robot_pose
from .persist import identity_digest, LatchState
from .pose_input import InputError, joint_lengths
from .stamps import JointHistory, skew_problem, StampTracker
from ..kinematics import Robot

SOURCE_MOCAP, SOURCE_ENCODERS = 1, 2      # pr_singularity_monitor_msgs/SingularityStatus SOURCE_*
TRACK_TOL_M = 1e-6
"""An encoder-tracked pose whose leg lengths miss the encoders by more than this is not found."""
FIRST_TRACK_ITERATIONS = 50
"""Newton iterations when the branch is seeded from far away (initial_pose, a restored state)."""
JOINT_STEP_NOISE_M = 1e-3
"""Allowed on top of max_actuator_speed_m_s * dt between two accepted joint states: encoder
noise and stamp jitter, so that a sample stamped a little early is not called a glitch."""
MAX_UNSEEN_STEP_M = 0.02
"""The speed allowance never exceeds this, however long since the last accepted joint state
(a silence, stamps set ahead): a larger step is no glitch a tracker may follow. 20 mm: no single
step of up to 20 mm from the review's pose P left the tracker on another solution in 4,000
random trials of an outside attack; at 50 mm some did."""
MOVED_UNSEEN_SAMPLES = 3
"""This many consecutive too-large steps that agree with each other are the robot having moved
while unobserved, not a glitch: the branch is dropped (re-learned from mocap, or with encoders
seeded again at initial_pose) and they become the new reference."""
CONTINUITY_FACTOR, CONTINUITY_ABS = 0.5, 1e-6
"""A tracked step may leave its first-order prediction A(X)^-1 dq by at most this fraction of
it plus this much (m, rad): Newton's correction of a small step is of second order, a jump to
another forward-kinematics branch is not."""
SEED_MARGIN = 4.0
"""pose_source encoders: a seed is ambiguous when another real forward-kinematics solution of
the same lengths lies within this many branch tolerances of the seeded pose
(docs/fail-safety.md)."""
HOME_PATH_STEPS = 50
"""pose_source encoders: a restored branch is believed only where initial_pose's solution,
followed in this many steps along the straight path of the lengths, reaches it."""
MIN_CLEAN_SAMPLES = 3
"""A reset needs at least this many clean samples of each required stream (two input periods)
besides reset_window_s of them."""
SAME_SOLUTION = 1e-3
"""Two poses closer than this many branch tolerances are one forward-kinematics solution."""
INDEX_STOPS = (Reason.DET_BELOW_LIMIT | Reason.OMEGA_BELOW_LIMIT | Reason.AC_POINT
               | Reason.ASSEMBLY_MODE)
"""Reasons of a tracked pose near a singularity, where branches meet: with pose_source encoders
the branch's identity is unverified from then on."""
NAN4 = (math.nan,) * 4
NAN6 = (math.nan,) * 6
_BAD_OR_IK = Reason.BAD_INPUT | Reason.IK_MISMATCH


def _max_abs_diff(a: typing.Sequence[float], b: typing.Sequence[float]) -> float:
    """Return max |a_i - b_i|, taken in order (as the generator form it replaces)."""
    return max(map(abs, map(operator.sub, a, b)))


class Status(typing.NamedTuple):
    """One published sample (our SingularityStatus without the ROS types)."""

    stamp: float
    source: int
    pose: tuple
    q: tuple
    det_jd: float
    det_jd_raw: float
    omega_deg: tuple
    dominant_pair: tuple
    omega_min_deg: float
    linear_gap: float
    ik_residual: float
    encoder_pose: tuple
    encoder_det_jd: float
    encoder_omega_min_deg: float
    age_s: float
    level: int
    stop: bool
    reason: int
    latched_reason: int
    reason_text: str
    speed_scale: float = 0.0
    time_to_limit_s: float = math.nan
    escape_q: tuple = NAN4
    w: tuple = ()              # 4 unit OTS axes of the judged pose (empty when rejected)
    v: tuple = ()              # their linear parts (vx, vz)


class _Stream:
    """Receipt bookkeeping of one input stream."""

    def __init__(self, name: str) -> None:
        self.name = name
        self.input_key = f'{name}_input'        # its episode key (built once, not per sample)
        self.stamps = StampTracker(name)
        self.first_rx: float | None = None      # steady time of the first message
        self.last_rx: float | None = None       # steady time of the last ACCEPTED message
        self.clean_since: float | None = None   # accepted and safe without a break since then
        self.clean_count = 0                    # samples in that clean run
        self.received = 0
        self.rejected = 0
        self.rejected_age = 0
        self.last_age: float = math.nan          # age of the newest judged sample (s)

    def received_at(self, now_steady: float) -> None:
        self.received += 1
        if self.first_rx is None:
            self.first_rx = now_steady


class _Joint(typing.NamedTuple):
    """An accepted joint state with the encoder-tracked pose at it."""

    q: tuple
    branch: Pose | None        # None: branch not known yet, or lost
    det_jd: float
    omega_min_deg: float
    lost: bool = False         # tracking failed at this joint state


NO_JOINT = _Joint(NAN4, None, math.nan, math.nan)


def identity_of(robot: Robot, limits: typing.Any) -> str:
    """Digest of a build (every geometry parameter and stroke) and of its stop limits."""
    g = robot.geometry
    return identity_digest({
        **{f.name: getattr(g, f.name) for f in dataclasses.fields(g) if f.name != 'name'},
        'det_jd_limit': limits.det_jd_limit, 'omega_limits_deg': limits.pair_limits})


class MonitorCore:
    """Inputs in, decisions out; see the module docstring for the clocks."""

    def __init__(self, robot: Robot, config: CoreConfig) -> None:
        self.robot = robot
        self.config = config
        # the per-sample arithmetic, Python or compiled (config.core); the rules stay here
        self.arith = arithmetic(config.core, robot.single.base, robot.single.plat,
                                config.mocap_to_base, config.body_to_platform)
        self.pose = _Stream('pose')
        self.joints = _Stream('joint state')
        timeouts = {self.pose: config.pose_timeout_s, self.joints: config.joint_timeout_s}
        self.required = {'both': (self.pose, self.joints), 'mocap': (self.pose, self.joints),
                         'encoders': (self.joints,)}[config.pose_source]
        self._watched = [(stream, timeouts[stream]) for stream in self.required]
        self.history = JointHistory()
        self.latch = StopLatch()
        self.latch_note = ''                    # why a restored latch holds, e.g. corrupt file
        self.mode_sign = config.assembly_mode
        self.branch: Pose | None = None
        self._branch_far = False               # restored from a state file: Newton from far
        self._encoders = config.pose_source == 'encoders'
        # encoders: the branch's identity is known only from an unambiguous seed (initial_pose
        # or a restored branch) and is lost near a singularity or at a jump
        self._verified = not self._encoders
        self._unverified_why = ''
        # encoders: once the branch's identity was lost after start (near a singularity, a
        # jump, a move unobserved) only accept_assembly_mode seeds it again: an operator's
        # word that the robot is at initial_pose in its assembly mode, which the encoders
        # alone cannot tell (another assembly mode can have the same lengths)
        self.identity_lost = False
        self._restored_seed: Pose | None = None
        self._refused_seed: tuple[tuple, str] | None = None   # (q, why) of the last refusal
        self._last_joint: tuple[float, tuple, float] | None = None  # (stamp, q, rx) accepted
        self._joint_rebased = False             # stamps re-based since: dt from receipt times
        self._unseen: tuple[float, tuple, int] | None = None   # too-large steps in a row
        g = robot.geometry
        self._q_range = (0.5 * min(g.q_min), 1.5 * max(g.q_max))   # beyond: no actuator's
        # a pose within one branch tolerance of a seed has lengths within this of the seed's
        # (translation, plus each platform point turned by at most the angle tolerance twice):
        # farther lengths need no Newton to be told they do not match
        r_max = max(math.hypot(*p) for p in g.platform_points.tolist())
        self._seed_q_bound = 1.1 * (config.branch_tolerance_m
                                    + 2.0 * r_max * math.radians(config.branch_tolerance_deg))
        self.persist_error = ''                 # set by the node while the state file fails
        self.last_pose_reason: Reason | None = None
        self.last_pose: Pose | None = None
        self.last_joint_reason: Reason | None = None
        self.last_level = Level.STOP               # level and indices of the newest judged sample
        self.last_indices: typing.Any = None
        self.stale: list[str] = []
        self.on_state_change: typing.Callable[[LatchState], None] | None = None
        self.on_stop_change: typing.Callable[[bool], None] | None = None
        self.on_problem: typing.Callable[[str, bool, str], None] | None = None
        self._tol_rad = math.radians(config.branch_tolerance_deg)
        self.approach = self.arith.approach(config.approach, config.limits.warn_margin)
        self._last_values: tuple | None = None     # the previous pose's raw numbers
        self._repeats = 0
        self.digest = identity_of(robot, config.limits)
        """The build and limits this monitor judges with, recorded in the state file."""

    # --- persistence --------------------------------------------------------------------

    def state(self) -> LatchState:
        branch = None if self.branch is None or not self._verified else tuple(self.branch)
        return LatchState(self.latch.stopped, int(self.latch.latched), self.mode_sign, branch,
                          self.latch.armed, self.identity_lost, self.digest)

    def restore(self, saved: LatchState | None, error: str = '') -> None:
        """
        Start from the previous run's state file.

        A latched state keeps the stop until a reset; an unreadable file (error) counts as latched;
        None and no error: clean start.
        """
        if error:
            self.hold_latched(f'state file unreadable, treated as latched: {error}')
            return
        if saved is None:
            return
        foreign = self._foreign_state(saved)
        if foreign:
            # never a clean start, and nothing of the file (branch, assembly mode) is used
            self.hold_latched(f'state file {foreign}: held as latched until a reset',
                              Reason(saved.latched_reason) if saved.stopped and saved.armed
                              else Reason.NONE)
            return
        if self.config.assembly_mode == 0 and saved.assembly_mode_sign:
            self.mode_sign = saved.assembly_mode_sign
        if saved.stopped and saved.armed:
            # any latched stop, NO_DATA included (the start-up stop is the one not armed)
            self.latch.restore(Reason(saved.latched_reason))
            self.latch_note = 'stop latched before this start'
            self.identity_lost = self._encoders and saved.identity_lost
            if saved.branch_pose is not None and self._encoders:
                self._restored_seed = tuple(saved.branch_pose)   # a seed candidate only
            elif saved.branch_pose is not None:
                self.branch = tuple(saved.branch_pose)
                self._branch_far = True

    def hold_latched(self, note: str, reason: Reason = Reason.NONE) -> None:
        """Start in a latched stop (reason + LATCHED) that only a reset clears; say why."""
        self.latch.restore(reason)
        self.latch_note = note

    def _foreign_state(self, saved: LatchState) -> str:
        """Why a state file is not this monitor's to restore from ('' when it is)."""
        if not saved.identity_digest:
            return ('has no digest of the build and limits it was written for (an older '
                    'version wrote it)')
        if saved.identity_digest != self.digest:
            return (f'was written for another build or other limits (digest '
                    f'{saved.identity_digest}, this monitor {self.digest})')
        if not self._encoders:
            return ''
        # encoders: the branch initial_pose selects decides the assembly mode; a file whose
        # branch or mode is the other one (another robot's file, a copy) is not believed
        home = self.arith.indices(*self.config.initial_pose).det_jd
        signs = [saved.assembly_mode_sign] if saved.assembly_mode_sign else []
        if saved.branch_pose is not None:
            signs.append(math.copysign(1, self.arith.indices(*saved.branch_pose).det_jd))
        if signs and not (home != 0.0 and all(sign == math.copysign(1, home)
                                              for sign in signs)):
            return ('holds a branch in another assembly mode (det_jd sign) than the one '
                    f'initial_pose selects (det_jd {home:+.4f} m^2 there)')
        if saved.branch_pose is not None:
            reached = self._branch_from_home(self.arith.inverse(tuple(saved.branch_pose)))
            if reached is None or self._apart(reached, tuple(saved.branch_pose)) > 1.0:
                return ('holds a branch that initial_pose does not select (another solution '
                        'of the same lengths, or one not reached from initial_pose without '
                        'coming near a singularity)')
        return ''

    def _branch_from_home(self, q: typing.Sequence[float]) -> Pose | None:
        """
        Follow initial_pose's solution to the lengths q along the straight path in q.

        HOME_PATH_STEPS Newton continuations; None when a step is lost or det_jd comes within
        the det_jd limit (near a singularity the branches meet: the path decides nothing).
        """
        x = tuple(self.config.initial_pose)
        q_home = self.arith.inverse(x)
        limit = self.config.limits.det_jd_limit
        for k in range(1, HOME_PATH_STEPS + 1):
            f = k / HOME_PATH_STEPS
            tracked = self.arith.track(x, tuple(a + (b - a) * f for a, b in zip(q_home, q)), 8)
            if not tracked.residual_m <= TRACK_TOL_M:
                return None
            x = tracked.pose
            if abs(self.arith.indices(*x).det_jd) < limit:
                return None
        return x

    # --- latch --------------------------------------------------------------------------

    def _latch(self, level: Level, reason: Reason) -> None:
        before = (self.latch.stopped, self.latch.latched, self.latch.armed)
        self.latch.update(level, reason)
        if (self.latch.stopped, self.latch.latched, self.latch.armed) != before:
            # the first judgement is news for the external stop even if the flag stays up
            self._changed(stop_changed=(self.latch.stopped, self.latch.armed) != (before[0],
                                                                                  before[2]))

    def _changed(self, stop_changed: bool) -> None:
        if self.on_state_change is not None:
            self.on_state_change(self.state())       # persisted before anyone sees the flag
        if stop_changed and self.on_stop_change is not None:
            self.on_stop_change(self.latch.stopped)

    def _learn_mode_sign(self, det_jd: float) -> None:
        """Learn the assembly mode, unless set: det_jd's sign at the first safe judged pose."""
        if self.mode_sign == 0 and det_jd != 0.0:
            self.mode_sign = 1 if det_jd > 0 else -1
            self._changed(stop_changed=False)

    def _verdict(self, stream: _Stream, reason: Reason, now_steady: float) -> None:
        """Book one judged sample of a stream: any reason breaks its clean run."""
        if reason:
            stream.clean_since = None
            self._latch(Level.STOP, reason)
            return
        if stream.clean_since is None:
            stream.clean_since, stream.clean_count = now_steady, 0
        stream.clean_count += 1

    def _reject(self, stream: _Stream, reason: Reason, text: str, now_steady: float) -> None:
        stream.rejected += 1
        if reason & Reason.STALE_INPUT:
            stream.rejected_age += 1
        self._problem(stream.input_key, True, f'{stream.name} rejected: {text}')
        self._verdict(stream, reason, now_steady)

    def _problem(self, key: str, active: bool, text: str = '') -> None:
        if self.on_problem is not None:
            self.on_problem(key, active, text)

    def _check_stamp(self, stream: _Stream, stamp: float, now_node: float) -> tuple[Reason, str]:
        policy = self.config.stamps
        if now_node <= 0.0:
            # Under use_sim_time the node clock reads 0 until the first /clock message, which
            # can reach the node after the first samples: they cannot be judged (no data yet,
            # not a fault of the input), and their stamps are not remembered.
            return Reason.NO_DATA, (f'{stream.name} not judged: node clock not started '
                                    '(no /clock yet)')
        problem = stream.stamps.check(stamp, now_node, policy)
        if problem:
            return Reason.BAD_INPUT, problem
        stream.last_age = age = now_node - stamp
        if policy.max_age_s > 0 and age > policy.max_age_s:
            return Reason.STALE_INPUT, (f'{stream.name} is {age:.3f} s old '
                                        f'(max_sample_age_s {policy.max_age_s})')
        return Reason.NONE, ''

    # --- joint states -------------------------------------------------------------------

    def on_joint_state(self, names: typing.Sequence[str], positions: typing.Sequence[float],
                       stamp: float, now_node: float, now_steady: float) -> Status | None:
        """Judge one joint state; a Status only with pose_source 'encoders'."""
        s = self.joints
        s.received_at(now_steady)
        previous = s.stamps.last
        reason, text = self._check_stamp(s, stamp, now_node)
        if previous is not None and s.stamps.last is not None and s.stamps.last < previous:
            self.history.clear()                    # the stream was re-based (publisher restart)
            self._joint_rebased = True              # the lengths stay comparable, stamps not
        if not reason:
            try:
                q = joint_lengths(names, positions, self.config.joint_names)
            except InputError as err:
                reason, text = Reason.BAD_INPUT, str(err)
        if not reason:
            reason, text = self._joint_step_problem(q, stamp, now_steady)
        if reason:
            self.last_joint_reason = reason
            self._reject(s, reason, text, now_steady)
            return self._rejected_status(stamp, SOURCE_ENCODERS, reason, text,
                                         now_node=now_node) \
                if self.config.pose_source == 'encoders' else None
        self._problem(s.input_key, False)
        s.last_rx = now_steady
        self._last_joint, self._joint_rebased, self._unseen = (stamp, q, now_steady), False, None
        judged = self.config.pose_source != 'mocap'
        level, reason, detail, entry, ind = self._track_and_judge(q, judged)
        self.history.add(stamp, entry)
        self.last_joint_reason = reason
        if judged:
            self._verdict(s, reason, now_steady)
            self._unsafe_problem('encoder_unsafe', 'STOP (encoder pose)', reason, detail)
        else:
            self._verdict(s, Reason.NONE, now_steady)      # accepted: all mocap mode asks
        if self.config.pose_source != 'encoders':
            return None
        if ind is None:
            return self._rejected_status(stamp, SOURCE_ENCODERS, reason, detail, q)
        if level != Level.STOP:
            self._latch(level, Reason.NONE)
        return self._make_status(stamp, SOURCE_ENCODERS, entry.branch, ind, 0.0, entry,
                                 s.last_age, level, reason, detail)

    def _joint_step_problem(self, q: tuple, stamp: float,
                            now_steady: float) -> tuple[Reason, str]:
        """
        Judge a joint state's lengths and step: BAD_INPUT for an impossible one.

        BAD_INPUT for lengths no actuator can have (below half the shortest or above 1.5
        times the longest stroke end: overflow, a unit error) and for a step from the last
        accepted joint state faster than max_actuator_speed_m_s: a glitch, which must not move
        the tracked branch.
        """
        lo, hi = self._q_range
        if not all(lo <= v <= hi for v in q):
            shown = ', '.join(f'{v:.6g}' for v in q)
            return Reason.BAD_INPUT, (f'actuator lengths [{shown}] m outside the physically '
                                      f'possible [{lo:.3f}, {hi:.3f}] m')
        if self._last_joint is None:
            return Reason.NONE, ''
        last_stamp, last_q, last_rx = self._last_joint
        # after a re-base the stamps are not comparable: our own receipt times instead
        dt = max(now_steady - last_rx if self._joint_rebased else stamp - last_stamp, 0.0)
        step = _max_abs_diff(q, last_q)
        if step <= self._allowed_step(dt):
            return Reason.NONE, ''
        text = (f'joint step of {step * 1000:.1f} mm in {dt * 1000:.1f} ms is faster than '
                f'max_actuator_speed_m_s {self.config.max_actuator_speed_m_s} (+1 mm, at most '
                f'{MAX_UNSEEN_STEP_M * 1000:.0f} mm): a glitch')
        run = self._unseen
        if run is not None and (_max_abs_diff(q, run[1])
                                <= self._allowed_step(max(now_steady - run[0], 0.0))):
            self._unseen = (now_steady, q, run[2] + 1)
        else:
            self._unseen = (now_steady, q, 1)
        if self._unseen[2] < MOVED_UNSEEN_SAMPLES:
            return Reason.BAD_INPUT, text
        # the robot moved while unobserved: whatever branch was tracked is unknown now
        self._last_joint, self._joint_rebased, self._unseen = (stamp, q, now_steady), False, None
        self._lose_branch('the encoders moved with no sample in between')
        return Reason.BAD_INPUT | Reason.ASSEMBLY_MODE, (
            f'the encoders moved {step * 1000:.1f} mm with no sample in between: branch unknown')

    def _lose_branch(self, why: str) -> None:
        """
        Forget the tracked branch.

        The tracked branch is gone: re-learned from the next valid mocap pose, or with
        encoders seeded again only by accept_assembly_mode.
        """
        self.branch, self._verified = None, not self._encoders
        if self._encoders:
            self.identity_lost, self._unverified_why = True, why

    def _allowed_step(self, dt: float) -> float:
        return (min(self.config.max_actuator_speed_m_s * dt, MAX_UNSEEN_STEP_M)
                + JOINT_STEP_NOISE_M)

    def _apart(self, a: Pose, b: Pose) -> float:
        """Distance of two poses in branch tolerances (the larger of position and angles)."""
        d_pos = math.hypot(a[0] - b[0], a[1] - b[1])
        d_ang = max(abs((a[2] - b[2] + math.pi) % (2 * math.pi) - math.pi),
                    abs((a[3] - b[3] + math.pi) % (2 * math.pi) - math.pi))
        return max(d_pos / self.config.branch_tolerance_m, d_ang / self._tol_rad)

    def _seed(self, q: tuple, candidates: typing.Sequence[tuple[str, Pose]]
              ) -> tuple[Pose | None, str]:
        """
        Return the forward-kinematics solution of q at a candidate pose, if unambiguous.

        The forward-kinematics solution of q at a candidate pose, if it is unambiguous: within
        one branch tolerance of the candidate, no other real solution of q (complete FK) within
        SEED_MARGIN tolerances of it, and, while an unverified branch is still tracked, the
        same solution as that branch (else the robot may have changed assembly mode through the
        singularity it came near). (None, why) otherwise.
        """
        why = 'no seed'
        for name, seed in candidates:
            q_off = _max_abs_diff(q, self.arith.inverse(seed))
            if not q_off <= self._seed_q_bound:
                why = f'the encoders do not match {name} (lengths {q_off * 1000:.0f} mm off)'
                continue
            tracked = self.arith.track(seed, q, FIRST_TRACK_ITERATIONS)
            if not tracked.residual_m <= TRACK_TOL_M:
                why = f'no forward-kinematics solution of the encoders near {name}'
                continue
            off = self._apart(tracked.pose, seed)
            if off > 1.0:
                why = (f'the encoders do not match {name}: the nearest solution is {off:.1f} '
                       'branch tolerances away')
                continue
            if (self._refused_seed is not None
                    and _max_abs_diff(q, self._refused_seed[0]) < 1e-4):
                return None, self._refused_seed[1]          # the complete FK costs ~10 ms
            apart = sorted(self._apart(tuple(p), tracked.pose)
                           for p in self.robot.forward(q, self.config.core).poses)
            if not apart or apart[0] > SAME_SOLUTION:
                why = f'the complete forward kinematics does not confirm the pose at {name}'
            elif len(apart) > 1 and apart[1] < SEED_MARGIN:
                why = (f'ambiguous at {name}: another forward-kinematics solution lies '
                       f'{apart[1]:.2f} branch tolerances away (< {SEED_MARGIN})')
            else:
                disagree = self._disagrees(q, tracked.pose)
                if not disagree:
                    self._refused_seed = None
                    return tracked.pose, ''
                return None, f'at {name}: {disagree}'
            self._refused_seed = (q, why)
            return None, why
        return None, why

    def _disagrees(self, q: tuple, seeded: Pose) -> str:
        """Why a seed contradicts the branch still tracked (unverified), '' if it does not."""
        if self.branch is None or self._verified:
            return ''
        here = self.arith.track(self.branch, q, 8)
        if not here.residual_m <= TRACK_TOL_M:
            return ''
        off = self._apart(here.pose, seeded)
        if off <= 1.0:
            return ''
        return (f'the tracked branch is on another solution of these lengths ({off:.1f} branch '
                'tolerances away): the assembly mode may have changed; with encoders alone this '
                'cannot be told apart (see docs/fail-safety.md)')

    def _seed_candidates(self) -> list[tuple[str, Pose]]:
        # initial_pose first: where the encoders match it, its branch wins over the file's
        out = [('initial_pose', tuple(self.config.initial_pose))]
        return out + ([('the restored branch', self._restored_seed)] if self._restored_seed
                      else [])

    def _jumped(self, start: Pose, tracked: typing.Any) -> bool:
        """Tell if the tracked step left its first-order prediction: another branch (a jump)."""
        lin = tracked.linear_step
        if lin is None:
            return False
        dev = _max_abs_diff(map(operator.sub, tracked.pose, start), lin)
        return dev > CONTINUITY_FACTOR * max(map(abs, lin)) + CONTINUITY_ABS

    def _track_and_judge(self, q: tuple, judged: bool) -> tuple[Level, Reason, str, _Joint,
                                                                typing.Any]:
        """Follow the branch to q; with judged, the encoder pose's own indices and decision."""
        if self._encoders and (self.branch is None or not self._verified):
            seeded, why = ((None, f'{self._unverified_why}: only accept_assembly_mode at '
                                  'initial_pose seeds it again') if self.identity_lost
                           else self._seed(q, self._seed_candidates()))
            if seeded is not None:
                self.branch, self._verified, self._restored_seed = seeded, True, None
                self._changed(stop_changed=False)
            elif self.branch is None:
                return (Level.STOP, Reason.ASSEMBLY_MODE, f'branch unknown: {why}',
                        _Joint(q, None, math.nan, math.nan, lost=True), None)
        if self.branch is None:
            return (Level.STOP, Reason.NO_DATA if judged else Reason.NONE,
                    'no branch pose yet (waiting for a valid mocap pose)',
                    _Joint(q, None, math.nan, math.nan), None)
        iterations = FIRST_TRACK_ITERATIONS if self._branch_far else 8
        start = self.branch
        tracked = self.arith.track(start, q, iterations)
        lost = ''
        if not tracked.residual_m <= TRACK_TOL_M:
            lost = (f'the encoder-tracked branch is lost (leg lengths missed by '
                    f'{tracked.residual_m * 1000:.3g} mm)')
        elif not self._branch_far and self._jumped(start, tracked):
            lost = ('the encoder-tracked pose jumped off its first-order path (another forward-'
                    'kinematics branch)')
            self._lose_branch('the tracked pose jumped')
        if lost:
            return (Level.STOP, Reason.ASSEMBLY_MODE if judged else Reason.NONE, lost,
                    _Joint(q, None, math.nan, math.nan, lost=True), None)
        self.branch = tracked.pose
        self._branch_far = False
        if not judged:
            return Level.OK, Reason.NONE, '', _Joint(q, tracked.pose, math.nan, math.nan), None
        ind = judged_view(self.arith.indices(*tracked.pose, legs=tracked.legs),
                          self.config.limits)
        level, reason = judge(ind.det_jd, ind.omega_min_deg, self.mode_sign, self.config.limits,
                              ind.omega_deg)
        broken = self.robot.pose_violations(tracked.pose, ind.q)
        if broken:
            reason |= Reason.OUT_OF_WORKSPACE
        if self._encoders and not self._verified:
            reason |= Reason.ASSEMBLY_MODE
            broken = [f'branch not verified ({self._unverified_why}): bring the robot to '
                      'initial_pose', *broken]
        elif self._encoders and reason & INDEX_STOPS:
            self._verified, self.identity_lost = False, True
            self._unverified_why = 'the tracked pose came near a singularity, where branches meet'
        if reason:
            level = Level.STOP
        if self.config.pose_source == 'encoders':
            self.last_level, self.last_indices = level, ind
        if self.config.pose_source == 'encoders' and not reason:
            self._learn_mode_sign(ind.det_jd)
        return level, reason, '; '.join(broken), _Joint(q, tracked.pose, ind.det_jd,
                                                        ind.omega_min_deg), ind

    # --- poses --------------------------------------------------------------------------

    def on_pose(self, frame_id: str, stamp: float, position: typing.Sequence[float],
                orientation: typing.Sequence[float], now_node: float,
                now_steady: float) -> Status | None:
        """Judge one mocap pose (x, y, z; qx, qy, qz, qw); None with pose_source 'encoders'."""
        if self.config.pose_source == 'encoders':
            return None
        if self.config.mocap_frame_id and frame_id != self.config.mocap_frame_id:
            return self._pose_in(stamp, None, now_node, now_steady, Reason.BAD_INPUT,
                                 f"frame '{frame_id}' is not '{self.config.mocap_frame_id}'")
        return self._pose_in(stamp, (*position, *orientation), now_node, now_steady)

    def on_robot_pose(self, stamp: float, pose: typing.Sequence[float], now_node: float,
                      now_steady: float) -> Status | None:
        """
        Judge one pose given in robot coordinates (x, z, theta, psi).

        As the builders' stack publishes it (pr_msgs/PRArrayH, PRMocap); the same rules as
        on_pose, no transform.
        """
        if self.config.pose_source == 'encoders':
            return None
        return self._pose_in(stamp, tuple(pose), now_node, now_steady)

    def _pose_in(self, stamp: float, values: tuple | None, now_node: float, now_steady: float,
                 reason: Reason = Reason.NONE, text: str = '') -> Status:
        """values: 7 numbers (mocap position + quaternion) or 4 (robot coordinates)."""
        s = self.pose
        s.received_at(now_steady)
        if not reason:
            reason, text = self._check_stamp(s, stamp, now_node)
        if not reason:
            reason, text = self._repeat_problem(values)
        paired = newest = None
        if not reason:
            paired, newest = self.history.nearest(stamp), self.history.newest()
            reason, text = self._pairing_problem(stamp, paired, newest)
        if not reason:
            try:
                measured = (self.arith.convert(*values) if len(values) == 7
                            else robot_pose(values))
            except InputError as err:
                reason, text = Reason.BAD_INPUT, str(err)
        if reason:
            self.last_pose_reason = reason
            self._reject(s, reason, text, now_steady)
            return self._rejected_status(stamp, SOURCE_MOCAP, reason, text, now_node=now_node)
        self._problem(s.input_key, False)
        s.last_rx = now_steady
        return self._judge_pose(stamp, measured, paired, now_steady)

    def _repeat_problem(self, values: tuple) -> tuple[Reason, str]:
        """
        Judge a pose stream for frozen repeats: STALE_INPUT after max_repeated_poses.

        A pose stream whose numbers repeat exactly, sample after sample, under fresh stamps
        is a frozen source re-published (the builders' x_mocap_sync does that when the cameras
        drop out): STALE_INPUT after max_repeated_poses repeats.
        """
        limit = self.config.max_repeated_poses
        if not limit:
            return Reason.NONE, ''
        if values == self._last_values:
            self._repeats += 1
        else:
            self._last_values, self._repeats = values, 0
        if limit and self._repeats >= limit:
            return Reason.STALE_INPUT, (f'pose values repeated {self._repeats} times '
                                        f'(max_repeated_poses {limit}): the source is frozen')
        return Reason.NONE, ''

    def _pairing_problem(self, stamp: float, paired: typing.Any,
                         newest: typing.Any) -> tuple[Reason, str]:
        if paired is None:
            return Reason.NONE, ''
        problem = skew_problem(stamp, paired[0], self.config.stamps)
        if problem:
            return Reason.STALE_INPUT, problem
        lag = newest[0] - stamp
        if lag > self.config.stamps.max_skew_s:
            return Reason.STALE_INPUT, (f'pose lags the newest joint state by {lag:.3f} s '
                                        f'(max_stamp_skew_s {self.config.stamps.max_skew_s})')
        return Reason.NONE, ''

    def _judge_pose(self, stamp: float, measured: typing.Any, paired: typing.Any,
                    now_steady: float) -> Status:
        tol = self.config.tolerances
        x = measured.pose
        ind = judged_view(self.arith.indices(*x), self.config.limits)
        reason = Reason.NONE
        details = []
        if abs(measured.y_offset) > tol.y_offset_max_m:
            reason |= Reason.BAD_INPUT
            details.append(f'y offset {measured.y_offset:+.4f} m beyond {tol.y_offset_max_m} m')
        off_deg = math.degrees(measured.off_model_rad)
        if off_deg > tol.off_model_max_deg:
            reason |= Reason.BAD_INPUT
            details.append(f'rotation {off_deg:.2f} deg outside Ry*Rz '
                           f'(tolerance {tol.off_model_max_deg} deg)')
        broken = self.robot.pose_violations(x, ind.q)
        if broken:
            reason |= Reason.OUT_OF_WORKSPACE
            details.extend(broken)
        ik_residual = math.nan
        joint = None
        if paired is None:
            reason |= Reason.NO_DATA
            details.append('no joint state yet')
        else:
            joint = paired[1]
            ik_residual = _max_abs_diff(ind.q, joint.q)
            if not ik_residual <= tol.ik_residual_max_m:
                reason |= Reason.IK_MISMATCH
                details.append(f'mocap and encoders disagree by {ik_residual * 1000:.1f} mm '
                               f'(limit {tol.ik_residual_max_m * 1000:.1f} mm)')
        level, index_reason = judge(ind.det_jd, ind.omega_min_deg, self.mode_sign,
                                    self.config.limits, ind.omega_deg)
        if index_reason:
            reason |= index_reason
        if joint is not None and not reason & _BAD_OR_IK:
            reason |= self._branch_check(x, joint, details)
            if (joint.branch is None and self.config.pose_source == 'both'
                    and self.branch is not None and paired[0] == self.history.newest()[0]):
                joint = self._judge_first_joint(joint, now_steady)
        if reason:
            level = Level.STOP
        if level != Level.STOP:
            self._learn_mode_sign(ind.det_jd)
        self.last_pose_reason, self.last_pose = reason, x
        self.last_level, self.last_indices = level, ind
        detail = '; '.join(details)
        if self.config.pose_source == 'both' and self.last_joint_reason:
            # The encoder side's own verdict holds the stop too (already latched at its sample).
            level = Level.STOP
        self._verdict(self.pose, reason, now_steady)
        if level != Level.STOP:
            self._latch(level, Reason.NONE)
        self._unsafe_problem('unsafe', 'STOP', reason, detail)
        enc = joint if joint is not None else NO_JOINT
        return self._make_status(stamp, SOURCE_MOCAP, x, ind, ik_residual, enc, self.pose.last_age,
                                 level, reason, detail)

    def _judge_first_joint(self, joint: _Joint, now_steady: float) -> _Joint:
        """
        Judge the first joint state's encoder pose once this pose defines the branch.

        The newest joint state came before any branch was known, so it was not judged; now
        that this pose defines the branch, judge its encoder pose (so one valid pair suffices).
        """
        _, reason, detail, entry, _ = self._track_and_judge(joint.q, judged=True)
        self.last_joint_reason = reason
        self._verdict(self.joints, reason, now_steady)
        self._unsafe_problem('encoder_unsafe', 'STOP (encoder pose)', reason, detail)
        return entry

    def _unsafe_problem(self, key: str, label: str, reason: Reason, detail: str) -> None:
        """
        Book a judged pose's episode (the mocap pose's or the encoder pose's).

        Active for any reason but NO_DATA; its text is formatted only when it is active.
        """
        active = bool(reason) and reason != Reason.NO_DATA
        self._problem(key, active,
                      f'{label}: {reason_text(reason)} {detail}'.strip() if active else '')

    def _branch_check(self, x: Pose, joint: _Joint, details: list) -> Reason:
        """ASSEMBLY_MODE when the measured pose is off the branch tracked from the encoders."""
        branch = joint.branch
        if branch is None:
            if joint.lost:
                details.append('the encoder-tracked branch is lost')
                return Reason.ASSEMBLY_MODE
            # That joint state came before the branch was known: follow it there now (the
            # first valid pose defines the branch).
            seed = self.branch if self.branch is not None else x
            tracked = self.arith.track(seed, joint.q, FIRST_TRACK_ITERATIONS)
            if not tracked.residual_m <= TRACK_TOL_M:
                details.append('no forward-kinematics solution near the measured pose')
                return Reason.ASSEMBLY_MODE
            branch = tracked.pose
            if self.branch is None:
                self.branch = branch
                self._branch_far = False
                self._changed(stop_changed=False)
        d_pos = math.hypot(x[0] - branch[0], x[1] - branch[1])
        d_ang = max(abs((x[2] - branch[2] + math.pi) % (2 * math.pi) - math.pi),
                    abs((x[3] - branch[3] + math.pi) % (2 * math.pi) - math.pi))
        if d_pos <= self.config.branch_tolerance_m and d_ang <= self._tol_rad:
            return Reason.NONE
        details.append(f'pose {d_pos * 1000:.1f} mm / {math.degrees(d_ang):.1f} deg off the '
                       'encoder-tracked assembly branch')
        return Reason.ASSEMBLY_MODE

    # --- status -------------------------------------------------------------------------

    def _text(self, reason: Reason, detail: str) -> tuple[Reason, str]:
        if self.latch.stopped and not reason:
            reason = Reason.LATCHED
        elif self.latch.stopped and self.latch.latched & ~reason:
            reason |= Reason.LATCHED
        text = reason_text(reason)
        if reason & Reason.LATCHED:
            text += f' (latched: {reason_text(self.latch.latched)})'
            if self.latch_note:
                text += f' [{self.latch_note}]'
        if detail:
            text += f': {detail}'
        return reason, text

    def _make_status(self, stamp: float, source: int, x: Pose, ind: typing.Any,
                     ik_residual: float, enc: _Joint, age: float, level: Level, reason: Reason,
                     detail: str) -> Status:
        lim = self.config.limits
        r_det, r_om = relative_indices(ind.det_jd, ind.omega_min_deg, lim.det_jd_limit,
                                       lim.omega_limit_deg)
        if lim.omega_limits_deg:                # per-pair limits: the judged pairs' worst ratio
            r_om = judged_omega(ind.omega_deg, lim)[2]
        if enc.branch is not None and source == SOURCE_MOCAP:
            e_det, e_om = relative_indices(enc.det_jd, enc.omega_min_deg, lim.det_jd_limit,
                                           lim.omega_limit_deg)
            if math.isfinite(e_det) and math.isfinite(e_om):   # the worse of the two poses
                r_det, r_om = min(r_det, e_det), min(r_om, e_om)
        scale, ttl = self.approach.update(stamp, r_det, r_om,
                                          self.latch.stopped or level == Level.STOP)
        if self.approach.predicted(ttl):
            reason |= Reason.PREDICTED
            level = max(level, Level.WARN)
        way_out = self.arith.escape_q(x, lim.det_jd_limit, lim.omega_limit_deg, ind)
        shown, text = self._text(reason, detail)
        return Status(stamp, source, x, ind.q, ind.det_jd, ind.det_jd_raw, ind.omega_deg,
                      ind.dominant_pair, ind.omega_min_deg, ind.linear_gap, ik_residual,
                      enc.branch or NAN4, enc.det_jd, enc.omega_min_deg, age,
                      int(Level.STOP if self.latch.stopped else level), self.latch.stopped,
                      int(shown), int(self.latch.latched), text, scale, ttl, way_out,
                      ind.w, ind.v)

    def _rejected_status(self, stamp: float, source: int, reason: Reason, text: str,
                         q: tuple = NAN4, now_node: float = math.nan) -> Status:
        shown, full = self._text(reason, text)
        # no age without a stamp or a running node clock (sim time before /clock)
        age = now_node - stamp if stamp > 0.0 and now_node > 0.0 else math.nan
        self.approach.update(stamp, math.nan, math.nan, True)
        return Status(stamp, source, NAN4, q, math.nan, math.nan, NAN6, (0, 0), math.nan,
                      math.nan, math.nan, NAN4, math.nan, math.nan, age, int(Level.STOP),
                      True, int(shown), int(self.latch.latched), full)

    # --- watchdog, faults, reset, assembly mode -----------------------------------------

    def fault(self) -> None:
        """
        Latch a BAD_INPUT stop after an exception.

        An exception while handling an input or a timer: whatever it was is unjudged, so a
        latched BAD_INPUT stop, and no stream counts as clean from here.
        """
        for stream in self.required:
            stream.clean_since = None
        self._latch(Level.STOP, Reason.BAD_INPUT)

    def tick(self, now_steady: float, lost: typing.Sequence[str] = ()) -> list[str]:
        """
        Run the watchdog: raise STALE_INPUT for a silent or lost required stream.

        A required stream whose last accepted sample is older than its timeout, or whose
        publisher is gone (lost: stream names), raises STALE_INPUT. Returns why.
        """
        stale = list(lost)
        # a required stream that never sent anything is silent since the first joint state:
        # the encoders clock the builders' controller and start their reference generator, so
        # the unjudged start-up window (the one withheld from the external stop) ends one
        # timeout after it; poses before any joint state start no clock (a mocap system
        # running before the robot is the usual start-up)
        for stream, timeout in self._watched:
            ref = stream.last_rx if stream.last_rx is not None else stream.first_rx
            if ref is None:
                ref = self.joints.first_rx
            if ref is not None and now_steady - ref > timeout:
                stale.append(f'{stream.name} silent {now_steady - ref:.3f} s' if stream.last_rx
                             is not None else f'no {stream.name} accepted for '
                             f'{now_steady - ref:.3f} s' if stream.first_rx is not None
                             else f'no {stream.name} received {now_steady - ref:.3f} s after '
                             'the first joint state')
                stream.clean_since = None
        for stream in self.required:
            if any(item.startswith(stream.name) for item in lost):
                stream.clean_since = None
        self.stale = stale
        self._problem('stale', bool(stale), 'STOP: stale input: ' + ', '.join(stale))
        if stale:
            self._latch(Level.STOP, Reason.STALE_INPUT)
        return stale

    def reset(self, now_steady: float) -> tuple[bool, str]:
        """
        Clear the stop, only if every required stream was clean for reset_window_s.

        Only if every required stream was accepted, fresh and safe without a break for the last
        reset_window_s. Never commands motion.
        """
        if self.persist_error:
            return False, (f'reset refused: the latch cannot be persisted ({self.persist_error});'
                           ' a restart would then clear the stop')
        window = self.config.reset_window_s
        for stream, timeout in self._watched:
            if stream.last_rx is None or now_steady - stream.last_rx > timeout:
                return False, f'reset refused: no fresh accepted {stream.name}'
            if (stream.clean_since is None or now_steady - stream.clean_since < window
                    or stream.clean_count < MIN_CLEAN_SAMPLES):
                last = (self.last_pose_reason if stream is self.pose else self.last_joint_reason)
                why = reason_text(last) if last else 'not yet long enough'
                return False, (f'reset refused: {stream.name} not valid, fresh and safe for the '
                               f'last {window} s ({why})')
        if not self.latch.stopped:
            return True, 'not stopped; nothing to reset'
        cleared = reason_text(self.latch.latched)
        self.latch.clear()
        self.latch_note = ''
        self._changed(stop_changed=True)
        return True, f'stop cleared (was {cleared})'

    def accept_assembly_mode(self, now_steady: float) -> tuple[bool, str]:
        """
        Relearn the assembly mode and branch from the current measured pose.

        Only if that sample was otherwise valid and safe. Leaves the stop as it is: a reset must
        follow.
        """
        ignore = Reason.ASSEMBLY_MODE | Reason.LATCHED
        if self.config.pose_source == 'encoders':
            newest = self.history.newest()
            if (newest is None or self.joints.last_rx is None
                    or now_steady - self.joints.last_rx > self.config.joint_timeout_s):
                return False, 'refused: no fresh accepted joint state'
            pose, why = self._seed(newest[1].q,
                                   [('initial_pose', tuple(self.config.initial_pose))])
            if pose is None:
                return False, f'refused: the branch cannot be disambiguated ({why})'
        else:
            if (self.last_pose is None or self.pose.last_rx is None
                    or now_steady - self.pose.last_rx > self.config.pose_timeout_s):
                return False, 'refused: no fresh accepted mocap pose'
            if self.last_pose_reason is None or self.last_pose_reason & ~ignore:
                why = reason_text(self.last_pose_reason or Reason.NO_DATA)
                return False, f'refused: the current pose is not otherwise valid and safe ({why})'
            pose = self.last_pose
        ind = self.arith.indices(*pose)
        level, reason = judge(ind.det_jd, ind.omega_min_deg, 0, self.config.limits, ind.omega_deg)
        if reason or self.robot.pose_violations(pose, ind.q) or ind.det_jd == 0.0:
            return False, f'refused: the current pose is not safe ({reason_text(reason)})'
        self.mode_sign = 1 if ind.det_jd > 0 else -1
        self.branch = tuple(pose)
        self._branch_far = not self._encoders     # encoders: an exact solution of the newest q
        self._verified, self._restored_seed, self.identity_lost = True, None, False
        self._changed(stop_changed=False)
        return True, (f'assembly mode relearned: det_jd sign {self.mode_sign:+d}, branch at x '
                      f'{pose[0]:.4f} m, z {pose[1]:.4f} m, '
                      f'theta {math.degrees(pose[2]):.2f} deg, '
                      f'psi {math.degrees(pose[3]):.2f} deg; the stop stays until a reset')
