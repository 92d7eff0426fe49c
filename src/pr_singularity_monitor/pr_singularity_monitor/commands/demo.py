"""The main job: singularity indices at the paper's published end poses, next to its numbers.

Later issues extend it to the shipped bags and the monitor node.
"""

from __future__ import annotations

import argparse
import math

import numpy as np

from ..kinematics import Robot
from ..paper import PUBLISHED_END_POSES
from .common import add_geometry_argument, fmt, format_table, load_robot


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_geometry_argument(parser)


def published_pose_table(robot: Robot) -> str:
    poses = np.array([[p.x, p.z, math.radians(p.theta_deg), math.radians(p.psi_deg)]
                      for p in PUBLISHED_END_POSES])
    ind = robot.indices(poses)
    classes = robot.classify(poses)
    rows = []
    for k, p in enumerate(PUBLISHED_END_POSES):
        rows.append([
            p.name, f"{p.x:.4f}", f"{p.z:.4f}", f"{p.theta_deg:.2f}", f"{p.psi_deg:.2f}",
            fmt(ind.det_jd[k], 4), "-" if p.det_jd is None else f"{p.det_jd:.4f}",
            fmt(ind.omega_deg[k, 5], 3), "-" if p.omega34_deg is None else f"{p.omega34_deg:.2f}",
            "{}{}".format(*ind.dominant_pair[k]), fmt(ind.omega_min_deg[k], 3),
            fmt(ind.linear_gap[k], 4), classes[k].value,
        ])
    header = ["pose", "x_m", "z_m", "theta_deg", "psi_deg", "det_jd", "paper", "O34_deg",
              "paper", "pair", "Omin_deg", "gap", "class"]
    return format_table(header, rows)


def run(args: argparse.Namespace) -> int:
    robot = load_robot(args)
    print("Singularity indices at the paper's published end poses (Tables 3, 4, 6; sec. 3.6)")
    print("det_jd = det(dq/dX); O34 = Omega_3,4 (deg); paper = the paper's theoretical value\n")
    print(published_pose_table(robot))
    return 0
