"""Assembly-mode tracking: which forward-kinematics branch the robot is on, and whether the
measured platform has left it for another solution of the same actuator lengths (paper sec.
4.4: singular or non-singular assembly changes at AC points). Pure; no ROS.
"""

from __future__ import annotations

import math

import numpy as np

from ..kinematics import Robot


class BranchTracker:
    """Follows the starting branch with the encoder lengths (Newton from the last branch pose)
    and measures how far the measured pose is from it."""

    def __init__(self, robot: Robot, tolerance_m: float, tolerance_deg: float) -> None:
        self.robot = robot
        self.tolerance_m = tolerance_m
        self.tolerance_rad = math.radians(tolerance_deg)
        self.branch: np.ndarray | None = None

    def update(self, measured: np.ndarray, q: np.ndarray) -> tuple[float, float, bool]:
        """(position gap m, angle gap rad, on the branch) for one sample.

        The first call takes the measured pose as the branch (the mode the robot started in).
        The branch then follows q alone, so a platform that jumps to another assembly mode with
        the same q shows as a gap even where det_jd and Omega look safe.
        """
        if self.branch is None:
            self.branch = np.array(measured, dtype=float)
        tracked = self.robot.track(self.branch, q)
        if np.all(np.isfinite(tracked)):
            self.branch = tracked
        d_pos = float(math.hypot(measured[0] - self.branch[0], measured[1] - self.branch[1]))
        d_ang = float(np.max(np.abs((measured[2:] - self.branch[2:] + math.pi) % (2 * math.pi)
                                    - math.pi)))
        return d_pos, d_ang, d_pos <= self.tolerance_m and d_ang <= self.tolerance_rad

    def reset(self) -> None:
        self.branch = None
