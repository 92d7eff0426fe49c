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
The governor's step: follow the reference where it is admissible, else the least deviation.

Modes: FOLLOWING (the command IS the reference, bit for bit, however fast it moves: the
braking margin makes a fast reference inadmissible earlier), DEVIATING (the reference would
break a margin: the command is the admissible point nearest the reference, reached at bounded
speed and acceleration), REJOINING (the reference is admissible
again by the hysteresis band: the command returns to it at bounded speed), HOLDING (no
admissible command within reach_m of the reference, the reference leaves the assembly mode or
cannot be solved, or the caller says hold: the last admissible command stays, and why is said).

Admissible: on the tracked branch (det_jd keeps its sign, the forward kinematics solves), every
judged r_j >= 1 + m_j (margin.py), inside the strokes by stroke_margin_m. The nearest point is
the projection, in actuator space (all four actuators), of the reference onto the constraints
linearised at the current command and the strokes, nearest in max_i |q_i - ref_i| for the
index that binds (Dykstra's alternating projections in a weighted norm, a fixed count); the
step towards it is clipped to max_speed / max_accel and then checked exactly (at
most three candidates, each one Newton solve and one closed-form evaluation); none admissible:
hold. Work per step is bounded: 5 evaluations for the gradients, at most 3 checks, 40
projection sweeps.
"""

from __future__ import annotations

import collections
import enum
import math
import typing

import numpy as np

from .config import GovernorConfig
from .margin import local, margins, ratios

TRACK_TOL_M = 1e-9
DYKSTRA_SWEEPS = 40
LINEAR_SLACK = 0.02          # extra r asked of the linearised constraints (the check is exact)
WEIGHT_FLOOR = 0.05          # least weight of an actuator in the projection, of the largest
SEGMENT_M = 0.002            # a followed step longer than this is checked every <= 2 mm along it
POSE_TOL_M = 1e-6            # a given reference pose must reproduce the reference's q this well
STALL_TICKS = 50             # no motion for this many steps while deviating: hold and say so
STALL_GOAL_M = 1e-4          # ... with the goal farther than this (blocked, not settled)
SLIDE_FRACTION = 0.25        # the slide step: half the step + this x max_speed up the gradient


class Mode(enum.IntEnum):
    FOLLOWING = 0
    DEVIATING = 1
    REJOINING = 2
    HOLDING = 3


class GovernorOutput(typing.NamedTuple):
    q: tuple                 # the command (m)
    mode: Mode
    reason: str              # why it deviates or holds ('' while following)
    deviation_m: float       # max |q_cmd - q_ref| over the actuators
    r_ref: float             # min r_j of the reference (on the tracked branch; nan: unknown)
    r_cmd: float             # min r_j of the command
    margin: float            # the margin of the command's binding index (nan: not computed)
    ref_safe: bool           # the unmodified reference is above the limits (their sing_pin)


def check_lengths(q_ref: typing.Sequence[float], pose_ref: typing.Sequence[float] | None,
                  q_meas: typing.Sequence[float] | None, hold: str = '') -> None:
    """Raise ValueError unless q_ref and each given input have four values, hold is a str."""
    if not isinstance(hold, str):
        raise ValueError(f'hold must be a str, got {type(hold).__name__}')
    if q_ref is None:
        raise ValueError('q_ref needs 4 values, got None')
    for name, values in (('q_ref', q_ref), ('pose_ref', pose_ref), ('q_meas', q_meas)):
        if values is None:
            continue
        if isinstance(values, (str, bytes)) or len(values) != 4:
            raise ValueError(f'{name} needs 4 values, got {values!r}')


class Governor:
    """One governor per robot; step() once per reference sample."""

    def __init__(self, kin: typing.Any, config: GovernorConfig, q_min: typing.Sequence[float],
                 q_max: typing.Sequence[float]) -> None:
        self.kin, self.config = kin, config
        sm = config.stroke_margin_m
        self.q_min = np.asarray(q_min, dtype=float)
        self.q_max = np.asarray(q_max, dtype=float)
        self.lo = self.q_min + sm
        self.hi = self.q_max - sm
        if np.any(self.lo >= self.hi):
            raise ValueError('stroke_margin_m leaves no stroke')
        self.judged = [True] + [lim > 0.0 for lim in config.limits.pair_limits]
        self.v: np.ndarray | None = None
        self.u = np.zeros(4)
        self.pose_v: tuple | None = None
        self.pose_ref: tuple | None = None
        self.q_ref_prev: np.ndarray | None = None
        self.mode = Mode.HOLDING
        self.mode_sign = 0.0
        self.t = 0.0
        self.flips: list[collections.deque] = [collections.deque() for _ in range(4)]
        self.dev_sign = [0.0] * 4
        self.stalled = 0

    # --- start ---------------------------------------------------------------------------

    def start(self, q: typing.Sequence[float], pose: typing.Sequence[float]) -> None:
        """Start where the robot is: q and its pose (the branch and assembly mode to keep)."""
        self.v = np.asarray(q, dtype=float).copy()
        self.pose_v = self.pose_ref = tuple(float(v) for v in pose)
        det = self.kin.indices(*self.pose_v).det_jd
        self.mode_sign = math.copysign(1.0, det) if det == det and det != 0 else 0.0
        self.u = np.zeros(4)
        self.q_ref_prev = None
        self.mode = Mode.REJOINING
        self.stalled = 0

    @property
    def started(self) -> bool:
        return self.v is not None

    # --- checks --------------------------------------------------------------------------

    def _inside(self, q: np.ndarray) -> bool:
        return bool(np.all(q >= self.lo) and np.all(q <= self.hi))

    def _solve(self, start: tuple, q: np.ndarray) -> tuple | None:
        tracked = self.kin.track(start, q.tolist(), 6)
        if not tracked.residual_m <= TRACK_TOL_M:
            return None
        return tuple(tracked.pose)

    def _sign_ok(self, det: float) -> bool:
        same = not self.mode_sign or math.copysign(1.0, det) == self.mode_sign
        return det == det and det != 0.0 and same

    def _deficit(self, r: typing.Sequence[float], m: typing.Sequence[float]) -> float:
        """Return the minimum over the judged indices of r_j - (1 + m_j) (nan if any is nan)."""
        d = math.inf
        for j in range(7):
            if self.judged[j]:
                e = r[j] - (1.0 + m[j])
                if e != e:
                    return math.nan
                d = e if e < d else d
        return d

    def _check(self, c: np.ndarray, m: np.ndarray, floor: float = 0.0,
               start: tuple | None = None) -> tuple[tuple, list] | None:
        """
        Return c's pose (solved from start, default the command's) and r_j if admissible.

        None if c is not admissible under margins m. floor < 0 (the command itself is inside
        the margin by -floor): a c that is not admissible is accepted if it is nearer
        admissible than that (recovery, never worse).
        """
        if not self._inside(c):
            return None
        pose = self._solve(self.pose_v if start is None else start, c)
        if pose is None:
            return None
        ind = self.kin.indices(*pose)
        r = ratios(ind, self.config.limits)
        if not self._sign_ok(ind.det_jd):
            return None
        if any(self.judged[j] and not r[j] >= 1.0 + m[j] for j in range(7)):
            if not floor < 0.0 or not self._deficit(r, m) > floor:
                return None
        return pose, r

    def _pose_matches(self, pose: typing.Sequence[float], ref: np.ndarray) -> bool:
        """Tell whether pose is finite and its inverse kinematics is ref (within POSE_TOL_M)."""
        if not all(math.isfinite(v) for v in pose):
            return False
        q = self.kin.inverse(tuple(float(v) for v in pose))
        return all(abs(q[i] - ref[i]) <= POSE_TOL_M for i in range(4))

    def _solve_ref(self, ref: np.ndarray) -> tuple | None:
        """
        Solve the reference's pose along the reference, or from the command's after a jump.

        Moving continuously (at most max_jump_m since the last sample), the reference is
        followed from its last pose, so that it is seen to leave the assembly mode; that
        failing, from the command's pose. After a jump (a glitch, or the sample after it) the
        last pose says nothing: the command's own pose, on the kept mode, is tried first.
        """
        prev = self.q_ref_prev
        jumped = prev is None or not float(np.max(np.abs(ref - prev))) <= self.config.max_jump_m
        first, second = (self.pose_v, self.pose_ref) if jumped else (self.pose_ref, self.pose_v)
        pose = self._solve(first, ref)
        if pose is not None and (not jumped or self._sign_ok(self.kin.indices(*pose).det_jd)):
            return pose
        again = self._solve(second, ref)
        return again if again is not None else pose

    def _segment_ok(self, ref: np.ndarray, m: np.ndarray) -> bool:
        """Every point of the straight step v -> ref, every <= SEGMENT_M, admissible."""
        n = int(math.ceil(float(np.max(np.abs(ref - self.v))) / SEGMENT_M))
        pose = self.pose_v
        for k in range(1, n):
            checked = self._check(self.v + (ref - self.v) * (k / n), m, start=pose)
            if checked is None:
                return False
            pose = checked[0]
        return True

    # --- the step ------------------------------------------------------------------------

    def step(self, q_ref: typing.Sequence[float], pose_ref: typing.Sequence[float] | None = None,
             q_meas: typing.Sequence[float] | None = None, hold: str = '') -> GovernorOutput:
        """Return the command for this reference sample (started first: see start())."""
        if self.v is None:
            raise RuntimeError('Governor.step before start()')
        check_lengths(q_ref, pose_ref, q_meas, hold)
        cfg = self.config
        period = cfg.period_s
        self.t += period
        ref = np.asarray(q_ref, dtype=float)
        finite = bool(np.all(np.isfinite(ref)))
        if q_meas is not None and not all(math.isfinite(v) for v in q_meas):
            q_meas = None                               # a non-finite measurement is none
        given = pose_ref is not None and finite and self._pose_matches(pose_ref, ref)
        if not given:                                   # none, not finite, or not ref's: solve
            pose_ref = self._solve_ref(ref) if finite else None
        if pose_ref is not None:
            pose_ref = tuple(float(v) for v in pose_ref)
            ind_ref = self.kin.indices(*pose_ref)
            r_ref = ratios(ind_ref, cfg.limits)
            ref_sign_ok = self._sign_ok(ind_ref.det_jd)
            if ref_sign_ok or not given:     # a given pose off the mode is judged (a hold),
                self.pose_ref = pose_ref     # never tracked from: the next one is sought anew
        else:
            r_ref, ref_sign_ok = [math.nan] * 7, False
        r_ref_min = min((r for r, j in zip(r_ref, self.judged) if j), default=math.nan)
        ref_safe = bool(ref_sign_ok and r_ref_min > 1.0)
        ref_vel = np.zeros(4) if self.q_ref_prev is None else (ref - self.q_ref_prev) / period
        self.q_ref_prev = ref
        fast = bool(np.max(np.abs(ref_vel)) > cfg.max_speed_m_s * (1 + 1e-9)
                    or np.max(np.abs(ref_vel - self.u)) > cfg.max_accel_m_s2 * period
                    * (1 + 1e-9))
        jump = float(np.max(np.abs(ref - self.v))) if finite else math.inf
        if hold:
            return self._hold(ref, r_ref_min, ref_safe, hold, q_meas)
        if (self.mode == Mode.FOLLOWING and ref_sign_ok and self._inside(ref)
                and r_ref_min >= cfg.near_ratio and jump <= SEGMENT_M):
            return self._follow(q_ref, ref, r_ref_min, ref_safe)
        loc = local(self.kin, self.pose_v, cfg.limits, cfg.fd_step)
        if loc is None:
            return self._hold(ref, r_ref_min, ref_safe, 'no gradient at the command (singular)')
        error = np.zeros(4) if q_meas is None else np.asarray(q_meas, dtype=float) - self.v
        m = margins(loc, cfg, error, self.u)
        ok_ref = ref_sign_ok and self._inside(ref) and all(
            not j or r >= 1.0 + mj for r, mj, j in zip(r_ref, m, self.judged))
        banded = ok_ref and all(not j or r >= 1.0 + mj + cfg.band
                                for r, mj, j in zip(r_ref, m, self.judged))
        why = ''
        if self.mode == Mode.FOLLOWING and ok_ref:
            if jump > cfg.max_jump_m:
                why = (f'the reference jumped {jump * 1000:.1f} mm in one sample: caught up '
                       'with at bounded speed')
            elif not self._segment_ok(ref, m):
                why = 'the straight step to the reference crosses the margin'
            else:
                return self._follow(q_ref, ref, r_ref_min, ref_safe, m)
        if self.mode in (Mode.DEVIATING, Mode.HOLDING) and banded:
            self.mode = Mode.REJOINING
        elif self.mode == Mode.REJOINING and not ok_ref:
            self.mode = Mode.DEVIATING
        elif self.mode == Mode.FOLLOWING:
            self.mode = Mode.DEVIATING
        if not ref_sign_ok:
            why = ('the reference cannot be solved on the assembly branch' if pose_ref is None
                   else 'the reference leaves the assembly mode (det_jd changes sign)')
            return self._hold(ref, r_ref_min, ref_safe, why, m=m)
        if self.mode == Mode.REJOINING and not fast and ok_ref:
            delta = ref - self.v                   # admissible and one step away: it IS the ref
            if self._within_limits(delta) and self._check(ref, m) is not None:
                return self._follow(q_ref, ref, r_ref_min, ref_safe, m)
        if not self._inside(ref):
            why = 'the reference is outside the strokes (less stroke_margin_m)'
        elif not why and ok_ref and float(np.max(np.abs(ref_vel))) > cfg.max_speed_m_s:
            why = 'catching up with a fast reference'
        goal = self._project(ref, loc, m)
        if goal is None or float(np.max(np.abs(goal - ref))) > cfg.reach_m:
            return self._hold(ref, r_ref_min, ref_safe,
                              f'no admissible command within {cfg.reach_m * 1000:g} mm of the '
                              'reference' + (f' ({why})' if why else ''), m=m)
        return self._move(ref, goal, loc, m, self._deficit(loc.r, m), r_ref_min, ref_safe, why)

    def _within_limits(self, delta: np.ndarray) -> bool:
        cfg, period = self.config, self.config.period_s
        return bool(np.all(np.abs(delta) <= cfg.max_speed_m_s * period)
                    and np.all(np.abs(delta / period - self.u)
                               <= cfg.max_accel_m_s2 * period))

    def _clip(self, delta: np.ndarray) -> np.ndarray:
        cfg, period = self.config, self.config.period_s
        vmax, dv = cfg.max_speed_m_s * period, cfg.max_accel_m_s2 * period * period
        lo = np.maximum(-vmax, self.u * period - dv)
        hi = np.minimum(vmax, self.u * period + dv)
        return np.clip(delta, lo, hi)

    def _project(self, ref: np.ndarray, loc: typing.Any, m: np.ndarray) -> np.ndarray | None:
        """
        Nearest point to ref of the linearised constraints at the command, and the box.

        Nearest in the deviation the proof reports, max_i |q_i - ref_i|: a Euclidean
        projection weighted by |dr/dq_i| of the index the reference breaks most (floored at
        WEIGHT_FLOOR of the largest), which moves every actuator that index depends on by the
        same amount, the least max-deviation when one index binds. Dykstra's alternating
        projections in that weighted norm, DYKSTRA_SWEEPS at most.
        """
        rows: list[tuple[list, float]] = []              # (a, b): a . q >= b
        v = self.v.tolist()
        for j in range(7):
            if not self.judged[j] or not math.isfinite(loc.r[j]):
                continue
            if loc.r[j] > 1.0 + m[j] + self.config.band + 0.5:
                continue                                       # far: cannot bind this step
            a = loc.dr_dq[j].tolist()
            if sum(c * c for c in a) <= 0.0:
                continue
            b = 1.0 + float(m[j]) + LINEAR_SLACK - loc.r[j] + sum(c * w for c, w in zip(a, v))
            rows.append((a, b))
        lo, hi = self.lo.tolist(), self.hi.tolist()
        x = ref.tolist()
        w = [1.0] * 4
        if rows:
            gaps = [b - sum(a[i] * x[i] for i in range(4)) for a, b in rows]
            worst = max(range(len(rows)), key=lambda k: gaps[k])
            top = max(abs(c) for c in rows[worst][0])
            w = [max(abs(c), WEIGHT_FLOOR * top) for c in rows[worst][0]]
        halves = []                                      # (a, a / w, a . (a / w), b)
        for a, b in rows:
            aw = [a[i] / w[i] for i in range(4)]
            halves.append((a, aw, sum(a[i] * aw[i] for i in range(4)), b))
        sets = len(halves) + 1
        corr = [[0.0] * 4 for _ in range(sets)]
        for _ in range(DYKSTRA_SWEEPS if halves else 1):
            moved = 0.0
            for s, c in enumerate(corr):
                y = [x[i] + c[i] for i in range(4)]
                if s < len(halves):
                    a, aw, norm2, b = halves[s]
                    gap = b - sum(a[i] * y[i] for i in range(4))
                    p = [y[i] + gap / norm2 * aw[i] for i in range(4)] if gap > 0.0 else y
                else:
                    p = [min(max(y[i], lo[i]), hi[i]) for i in range(4)]
                corr[s] = [y[i] - p[i] for i in range(4)]
                moved = max(moved, max(abs(p[i] - x[i]) for i in range(4)))
                x = p
            if moved < 1e-13:
                break
        if any(sum(a[i] * x[i] for i in range(4)) < b - 1e-9 for a, _, _, b in halves):
            return None
        out = np.array(x)
        return out if self._inside(out) else None

    def _guard_flips(self, c: np.ndarray, ref: np.ndarray) -> np.ndarray:
        """At most max_sign_changes_per_s changes of each actuator's deviation sign per second."""
        out = c.copy()
        for i in range(4):
            b = self.v[i] - ref[i]            # the side the command is on now (the reference
            if abs(b) >= 1e-7:                # may have crossed it): a flip is a crossing by
                self.dev_sign[i] = math.copysign(1.0, b)      # the command's own move
            d = c[i] - ref[i]
            s = 0.0 if abs(d) < 1e-7 else math.copysign(1.0, d)
            window = self.flips[i]
            while window and self.t - window[0] > 1.0:
                window.popleft()
            if s and self.dev_sign[i] and s != self.dev_sign[i]:
                if len(window) >= self.config.max_sign_changes_per_s:
                    # towards the reference at most max_speed, never past it (braking
                    # harder than max_accel on this actuator if that is what it takes)
                    vmax = self.config.max_speed_m_s * self.config.period_s
                    out[i] = self.v[i] + min(max(ref[i] - self.v[i], -vmax), vmax)
                    continue
                window.append(self.t)
            if s:
                self.dev_sign[i] = s
        return out

    def _slide(self, loc: typing.Any, m: np.ndarray, delta: np.ndarray) -> np.ndarray:
        """
        Half the step plus SLIDE_FRACTION x max_speed up the gradient of the binding index.

        Where the limit surface curves, a straight step towards the linearised goal can lose r
        however short it is: sliding outwards as it goes keeps the command moving along the
        surface instead of stuck (TRR16_VS2 near its det_jd = 0 crossing).
        """
        bind, best = -1, 0.0
        for j in range(7):
            if self.judged[j] and math.isfinite(loc.r[j]):
                e = loc.r[j] - float(m[j])
                if bind < 0 or e < best:
                    bind, best = j, e
        vmax = self.config.max_speed_m_s * self.config.period_s
        g = loc.dr_dq[bind].tolist() if bind >= 0 else [0.0] * 4
        top = 0.0
        for c in g:
            top = abs(c) if abs(c) > top else top
        esc = [c / top * SLIDE_FRACTION * vmax if top > 0.0 else 0.0 for c in g]
        return self._clip(np.array([0.5 * float(delta[i]) + esc[i] for i in range(4)]))

    def _move(self, ref: np.ndarray, goal: np.ndarray, loc: typing.Any, m: np.ndarray,
              d0: float, r_ref_min: float, ref_safe: bool, why: str) -> GovernorOutput:
        """Take a bounded, exactly checked step towards goal (d0: the command's own deficit)."""
        delta = self._clip(goal - self.v)
        gentlest = self._clip(np.zeros(4))
        for cand in (delta, 0.5 * delta, self._slide(loc, m, delta), gentlest):
            c = self._guard_flips(self.v + cand, ref)
            checked = self._check(c, m, d0)
            if checked is not None:
                blocked = (float(np.max(np.abs(c - self.v))) <= 1e-12
                           and float(np.max(np.abs(goal - self.v))) > STALL_GOAL_M)
                self.stalled = self.stalled + 1 if blocked else 0
                if self.stalled >= STALL_TICKS:
                    return self._hold(ref, r_ref_min, ref_safe,
                                      'no admissible step towards the reference (stalled)', m=m)
                self.mode = Mode.REJOINING if self.mode == Mode.REJOINING else Mode.DEVIATING
                reason = why or ('recovering: the command is inside the margin' if d0 < 0.0
                                 else 'rejoining the reference' if self.mode == Mode.REJOINING
                                 else 'the reference would break the margin')
                return self._emit(c, checked, ref, r_ref_min, ref_safe, reason, m)
        return self._hold(ref, r_ref_min, ref_safe, 'no admissible step', m=m)

    def _emit(self, c: np.ndarray, checked: tuple, ref: np.ndarray, r_ref_min: float,
              ref_safe: bool, reason: str, m: np.ndarray) -> GovernorOutput:
        pose, r = checked
        self.u = (c - self.v) / self.config.period_s
        self.v, self.pose_v = c, pose
        judged_r = [(rj, j) for j, rj in enumerate(r) if self.judged[j]]
        r_min, at = min(judged_r)
        return GovernorOutput(tuple(c.tolist()), self.mode, reason,
                              float(np.max(np.abs(c - ref))), r_ref_min, r_min, float(m[at]),
                              ref_safe)

    def _follow(self, q_ref: typing.Sequence[float], ref: np.ndarray, r_ref_min: float,
                ref_safe: bool, m: np.ndarray | None = None) -> GovernorOutput:
        self.u = (ref - self.v) / self.config.period_s
        self.v, self.pose_v, self.mode = ref, self.pose_ref, Mode.FOLLOWING
        self.stalled = 0                  # (the deviation's last sign is kept: chatter bound)
        margin = math.nan if m is None else float(np.min(m))
        return GovernorOutput(tuple(q_ref), Mode.FOLLOWING, '', 0.0, r_ref_min, r_ref_min,
                              margin, ref_safe)

    def _hold(self, ref: np.ndarray, r_ref_min: float, ref_safe: bool, why: str,
              q_meas: typing.Sequence[float] | None = None,
              m: np.ndarray | None = None) -> GovernorOutput:
        """
        Keep the last admissible command (or, told to hold, go where the robot is).

        Where the robot is: towards the measurement at most max_speed_m_s (never past it), and
        only a measurement inside the strokes that solves on the branch: a glitched encoder
        sample moves the command one bounded step at most, never to the glitch.
        """
        self.mode = Mode.HOLDING
        moved = False
        if q_meas is not None and all(map(math.isfinite, q_meas)):
            target = np.asarray(q_meas, dtype=float)
            if bool(np.all(target >= self.q_min) and np.all(target <= self.q_max)):
                vmax = self.config.max_speed_m_s * self.config.period_s
                delta = np.clip(target - self.v, -vmax, vmax)
                c = self.v + delta
                pose = self._solve(self.pose_v, c)
                if pose is not None:
                    self.u = delta / self.config.period_s
                    self.v, self.pose_v, moved = c, pose, True
        if not moved:
            self.u = np.zeros(4)
        held = ratios(self.kin.indices(*self.pose_v), self.config.limits)
        r_cmd = min(r for r, j in zip(held, self.judged) if j)
        return GovernorOutput(tuple(self.v.tolist()), Mode.HOLDING, why,
                              float(np.max(np.abs(self.v - ref))) if np.all(np.isfinite(ref))
                              else math.nan, r_ref_min, r_cmd,
                              math.nan if m is None else float(np.min(m)), ref_safe)
