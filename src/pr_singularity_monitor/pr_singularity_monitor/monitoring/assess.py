"""One measured sample -> indices + level + reasons. Pure; the monitor node calls it per pose."""

from __future__ import annotations

import dataclasses
import math
import typing

import numpy as np

from .decision import Level, Limits, LimitsError, Reason, judge
from ..kinematics import Robot
from .pose_input import PlatformPose


@dataclasses.dataclass(frozen=True)
class InputTolerances:
    """How far a measurement may stray from the robot's model before it is rejected."""

    y_offset_max_m: float = 0.01        # |y| of O_m; the RPU limb keeps y_m = 0
    off_model_max_deg: float = 3.0      # rotation outside Ry(theta) Rz(psi)
    ik_residual_max_m: float = 0.01     # max |q_IK(pose) - q_encoders|

    def __post_init__(self) -> None:
        for field in dataclasses.fields(self):
            value = getattr(self, field.name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise LimitsError(f"{field.name} must be a finite number > 0, got {value!r}")


class Assessment(typing.NamedTuple):
    """Everything the monitor publishes about one sample."""

    pose: np.ndarray           # (4,) x, z (m), theta, psi (rad)
    q: np.ndarray              # (4,) actuator lengths from IK of the pose (m)
    det_jd: float
    det_jd_raw: float
    omega_deg: np.ndarray      # (6,)
    dominant_pair: tuple[int, int]
    omega_min_deg: float
    linear_gap: float
    ik_residual: float         # m; NaN without joint states
    level: Level
    reason: Reason
    detail: str                # readable cause of input rejections, "" if none


def assess(robot: Robot, measured: PlatformPose, q_measured: np.ndarray | None, *,
           limits: Limits, tolerances: InputTolerances, mode_sign: int) -> Assessment:
    """Indices of the measured pose and the decision for it.

    Input problems add BAD_INPUT (y offset, rotation outside the robot's set),
    OUT_OF_WORKSPACE (bounds, strokes), IK_MISMATCH (encoders disagree with mocap) or NO_DATA
    (no joint state yet) to whatever the indices themselves say. Any reason is a STOP.
    """
    x, z, theta, psi = (float(v) for v in measured.x)
    ind = robot.single.indices(x, z, theta, psi)
    q_ik = np.array(ind.q)
    reason = Reason.NONE
    details = []
    if abs(measured.y_offset) > tolerances.y_offset_max_m:
        reason |= Reason.BAD_INPUT
        details.append(f"y offset {measured.y_offset:+.4f} m beyond {tolerances.y_offset_max_m} m")
    if math.degrees(measured.off_model_rad) > tolerances.off_model_max_deg:
        reason |= Reason.BAD_INPUT
        details.append(f"rotation {math.degrees(measured.off_model_rad):.2f} deg outside Ry*Rz "
                       f"(tolerance {tolerances.off_model_max_deg} deg)")
    broken = robot.pose_violations(measured.x, ind.q)
    if broken:
        reason |= Reason.OUT_OF_WORKSPACE
        details.extend(broken)
    ik_residual = math.nan
    if q_measured is None:
        reason |= Reason.NO_DATA
        details.append("no joint state yet")
    else:
        ik_residual = float(np.max(np.abs(q_ik - q_measured)))
        if not ik_residual <= tolerances.ik_residual_max_m:
            reason |= Reason.IK_MISMATCH
            details.append(f"mocap and encoders disagree by {ik_residual * 1000:.1f} mm "
                           f"(limit {tolerances.ik_residual_max_m * 1000:.1f} mm)")
    level, index_reason = judge(ind.det_jd, ind.omega_min_deg, mode_sign, limits)
    reason |= index_reason
    if reason:
        level = Level.STOP
    return Assessment(
        pose=np.array(measured.x, dtype=float), q=q_ik, det_jd=ind.det_jd,
        det_jd_raw=ind.det_jd_raw, omega_deg=np.array(ind.omega_deg),
        dominant_pair=ind.dominant_pair, omega_min_deg=ind.omega_min_deg,
        linear_gap=ind.linear_gap, ik_residual=ik_residual, level=level, reason=reason,
        detail="; ".join(details),
    )
