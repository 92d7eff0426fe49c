"""The main job: the paper's published end poses, then a trajectory replayed through the monitor.

Part 1 prints the indices at the paper's published end poses next to its numbers. Part 2 writes
a SYNTHETIC trajectory bag (an ideal robot: exact poses and encoders, no noise), replays it
through the real monitor node and prints where the stop flag rose. The shipped, simulated
bags replace the synthetic trajectory once they exist.
"""

from __future__ import annotations

import argparse
import math
import pathlib
import tempfile

import numpy as np

from ..kinematics import Robot
from ..paper import PUBLISHED_END_POSES
from .common import add_geometry_argument, fmt, format_table, load_robot

DEMO_START = np.array([0.1, 0.7, 0.0, 0.0])
DEMO_END = np.array([0.087, 0.705, math.radians(-3.93), math.radians(3.38)])  # VT2 end pose
DEMO_SAMPLES = 121


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_geometry_argument(parser)
    parser.add_argument("--rate", type=float, default=1.0, help="replay rate factor (default 1)")
    parser.add_argument("--no-replay", action="store_true",
                        help="only print the published-pose table")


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


def replay_demo(robot: Robot, rate: float, geometry: str | None) -> str:
    from ..nodes.pipeline import replay_through_monitor
    from ..sim.ideal import out_and_back, trajectory_bag

    poses = out_and_back(DEMO_START, DEMO_END, DEMO_SAMPLES)
    with tempfile.TemporaryDirectory() as tmp:
        bag = trajectory_bag(pathlib.Path(tmp) / "demo_out_and_back", robot, poses)
        params = {"geometry_file": geometry} if geometry else {}
        statuses = replay_through_monitor(bag, rate=rate, monitor_params=params)
    lines = [f"replayed {len(poses)} poses (synthetic, ideal robot) from (x, z, theta, psi) = "
             f"(0.100, 0.700, 0.00, 0.00) to the VT2 end pose and back; "
             f"{len(statuses)} statuses received"]
    stops = [s.stop for s in statuses]
    if True not in stops:
        lines.append("the monitor never raised the stop")
        return "\n".join(lines)
    k = stops.index(True)
    s = statuses[k]
    lines.append(f"stop raised at sample {k}: det_jd {s.det_jd:.5f} (limit "
                 f"{s.limits.det_jd_limit}), Omega_{s.dominant_pair[0]},{s.dominant_pair[1]} "
                 f"{s.omega_min_deg:.3f} deg (limit {s.limits.omega_limit_deg}), "
                 f"reason {s.reason_text}")
    lines.append(f"stop still latched at the last sample ({len(statuses) - 1}): {stops[-1]} "
                 f"(values recovered: det_jd {statuses[-1].det_jd:.5f}, "
                 f"Omega_min {statuses[-1].omega_min_deg:.3f} deg)")
    return "\n".join(lines)


def run(args: argparse.Namespace) -> int:
    robot = load_robot(args)
    print("Singularity indices at the paper's published end poses (Tables 3, 4, 6; sec. 3.6)")
    print("det_jd = det(dq/dX); O34 = Omega_3,4 (deg); paper = the paper's theoretical value\n")
    print(published_pose_table(robot))
    if not args.no_replay:
        print("\nReplay through the monitor node (SYNTHETIC trajectory, not a robot recording)")
        print(replay_demo(robot, args.rate, args.geometry))
    return 0
