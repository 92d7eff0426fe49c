"""Pre-flight check of a planned trajectory (CSV t,x,z,theta_deg,psi_deg) against the limits:
the samples below them, the first one, the dominant pair and the time left before it; the
lowest speed_scale and the first PREDICTED warning the live monitor would give along it.
"""

from __future__ import annotations

import argparse
import json

import numpy as np

from ..analysis.analyze import levels_along
from ..analysis.calibration import read_limits_yaml
from ..analysis.warnings import approach_along
from ..monitoring.decision import Level, Limits, LimitsError
from .common import (
    CliError,
    add_geometry_argument,
    fmt,
    format_table,
    load_robot,
    read_csv_columns,
)
from .indices import checked_poses

COLUMNS = ("t", "x", "z", "theta_deg", "psi_deg")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("plan", help="CSV with columns t,x,z,theta_deg,psi_deg (s, m, deg)")
    parser.add_argument("--limits", help="limits YAML (default: the paper's 0.015 / 1.80 deg)")
    parser.add_argument("--json", action="store_true")
    add_geometry_argument(parser)


def read_plan(path: str) -> tuple[np.ndarray, np.ndarray]:
    """Times (N,) and poses (N, 4, m and rad) of a plan; CliError for bad content."""
    arr = read_csv_columns(path, COLUMNS)
    if not np.all(np.isfinite(arr)):
        raise CliError(f"{path}: non-finite values")
    if np.any(np.diff(arr[:, 0]) <= 0):
        raise CliError(f"{path}: t must increase")
    x = arr[:, 1:].copy()
    x[:, 2:] = np.radians(x[:, 2:])
    return arr[:, 0], x


def run(args: argparse.Namespace) -> int:
    robot = load_robot(args)
    try:
        limits = (Limits() if not args.limits else
                  Limits(*read_limits_yaml(args.limits)[:2]))
    except (ValueError, LimitsError) as err:
        raise CliError(str(err)) from err
    t, x = read_plan(args.plan)
    checked_poses(robot, x)
    ind = robot.indices(x)
    levels = levels_along(ind, limits)
    below = [k for k, level in enumerate(levels) if level == Level.STOP]
    along = approach_along(t, ind, levels, limits)
    predicted = np.nonzero(along.predicted)[0]
    first_predicted = int(predicted[0]) if len(predicted) else None
    first = below[0] if below else None
    k_om = int(np.argmin(ind.omega_min_deg))
    k_det = int(np.argmin(np.abs(ind.det_jd)))
    result = {
        "samples": len(t),
        "first_sample": first,
        "first_time_s": None if first is None else float(t[first]),
        "time_left_s": None if first is None else float(t[first] - t[0]),
        "samples_below": len(below),
        "dominant_pair": [int(v) for v in ind.dominant_pair[first if first is not None else k_om]],
        "det_jd_min": float(ind.det_jd[k_det]),
        "det_jd_min_sample": k_det,
        "omega_min_deg": float(ind.omega_min_deg[k_om]),
        "omega_min_sample": k_om,
        "limits": {"det_jd_limit": limits.det_jd_limit, "omega_limit_deg": limits.omega_limit_deg},
        "speed_scale_min": float(np.min(along.speed_scale)),
        "first_predicted_sample": first_predicted,
        "first_predicted_time_s": None if first_predicted is None else float(t[first_predicted]),
    }
    if args.json:
        print(json.dumps(result, indent=2))
        return 0
    print(format_table(["samples", "below limits", "first", "t_first_s", "pair", "det_min",
                        "Omega_min_deg", "speed_min", "first_predicted"],
                       [[str(len(t)), str(len(below)), "-" if first is None else str(first),
                         "-" if first is None else f"{t[first]:.2f}",
                         "{}{}".format(*result["dominant_pair"]), fmt(result["det_jd_min"], 4),
                         fmt(result["omega_min_deg"], 3), fmt(result["speed_scale_min"], 3),
                         "-" if first_predicted is None else str(first_predicted)]]))
    if first is None:
        print(f"the plan stays above the limits (|det_jd| {limits.det_jd_limit}, "
              f"Omega {limits.omega_limit_deg} deg)")
    else:
        print(f"the plan crosses the limits at sample {first}, {t[first] - t[0]:.2f} s after its "
              f"start (pair {result['dominant_pair'][0]},{result['dominant_pair'][1]})")
    return 0
