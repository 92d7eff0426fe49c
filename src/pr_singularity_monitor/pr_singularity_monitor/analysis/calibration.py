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
The experimental benchmark of paper sec. 4.2 (Fig. 15).

Limits from test trajectories, checked on verification trajectories. Pure functions over
per-trajectory minima.
"""

from __future__ import annotations

import json
import math
import pathlib
import typing

import yaml

VERIFY_FRACTION = 0.3
"""Verification trajectories needed, as a fraction of the test trajectories (sec. 4.2)."""

NEAR_FACTOR = 0.5
"""An end point is "near" a limit when its index is within +-50% of the limit
(project convention)."""


class TrajectoryMinima(typing.NamedTuple):
    name: str
    det_jd_min: float             # |det_jd| minimum reached (before any loss of control)
    omega_min_deg: float          # smallest Omega reached (dominant pair)
    dominant_pair: tuple[int, int]
    completed: bool               # False: the execution lost control and was stopped
    stopped_at_sample: int | None
    det_jd_end: float             # |det_jd| at the last valid sample
    omega_end_deg: float


class Calibration(typing.NamedTuple):
    det_jd_limit: float
    omega_limit_deg: float
    det_jd_mean: float            # unrounded means
    omega_mean_deg: float
    n_test: int
    trajectories: list[str]


def round_limits(det_mean: float, omega_mean: float) -> tuple[float, float]:
    """Round as the paper does: thousandths for |J_D|, hundredths of a degree for Omega."""
    return round(det_mean, 3), round(omega_mean, 2)


def calibrate(minima: typing.Sequence[TrajectoryMinima]) -> Calibration:
    """Limit per index = mean of the minima reached in the test trajectories, rounded."""
    if not minima:
        raise ValueError('calibration needs at least one test trajectory')
    det = [m.det_jd_min for m in minima]
    om = [m.omega_min_deg for m in minima]
    if not all(math.isfinite(v) for v in det + om):
        raise ValueError('a test trajectory has non-finite minima')
    det_mean, om_mean = sum(det) / len(det), sum(om) / len(om)
    det_lim, om_lim = round_limits(det_mean, om_mean)
    return Calibration(det_lim, om_lim, det_mean, om_mean, len(minima), [m.name for m in minima])


class Verdict(typing.NamedTuple):
    name: str
    det_above_limit: bool  # min |det_jd| >= limit: the det_jd rule would not have stopped it
    omega_above_limit: bool
    lost_control: bool
    end_near_limit: bool
    det_rule_ok: bool             # not (above the det limit and lost control)
    omega_rule_ok: bool


class Verification(typing.NamedTuple):
    verdicts: list[Verdict]
    enough_trajectories: bool
    required: int
    det_limit_ok: bool
    omega_limit_ok: bool
    passed: bool
    problems: list[str]


def verify(minima: typing.Sequence[TrajectoryMinima], det_jd_limit: float, omega_limit_deg: float,
           n_test: int, near_factor: float = NEAR_FACTOR) -> Verification:
    """
    Check the protocol of the verification trajectories.

    >= 30% of n_test trajectories, end points near the limits, and no trajectory whose minimum
    stayed at or above a limit lost control (that limit then failed).
    """
    required = math.ceil(VERIFY_FRACTION * n_test)
    problems = []
    enough = len(minima) >= required
    if not enough:
        problems.append(f'{len(minima)} verification trajectories given, the protocol needs '
                        f'at least {required} (30% of {n_test} test trajectories)')
    verdicts = []
    for m in minima:
        det_above = m.det_jd_min >= det_jd_limit
        om_above = m.omega_min_deg >= omega_limit_deg
        near = (abs(m.det_jd_end - det_jd_limit) <= near_factor * det_jd_limit
                or abs(m.omega_end_deg - omega_limit_deg) <= near_factor * omega_limit_deg)
        lost = not m.completed
        verdicts.append(Verdict(m.name, det_above, om_above, lost, near,
                                not (det_above and lost), not (om_above and lost)))
        if not near:
            problems.append(f'{m.name}: end point not near the limits '
                            f'(|det_jd| {m.det_jd_end:.4f}, Omega {m.omega_end_deg:.2f} deg)')
    det_ok = all(v.det_rule_ok for v in verdicts)
    om_ok = all(v.omega_rule_ok for v in verdicts)
    for v in verdicts:
        if not v.det_rule_ok:
            problems.append(f'{v.name}: lost control with |det_jd| never below the limit')
        if not v.omega_rule_ok:
            problems.append(f'{v.name}: lost control with Omega never below the limit')
    passed = enough and all(v.end_near_limit for v in verdicts) and det_ok and om_ok
    return Verification(verdicts, enough, required, det_ok, om_ok, passed, problems)


PARAMS_NODE = '/**'                      # any node name and namespace (-r __ns:=/robot1)
LEGACY_PARAMS_NODES = ('singularity_monitor',)  # files written before: bare node name keys


PAIRS_ORDER = ('12', '13', '14', '23', '24', '34')


def write_limits_yaml(path: str | pathlib.Path, cal: Calibration,
                      unjudged_pairs: typing.Sequence[str] = ()) -> None:
    """
    Write the monitor's params file with the calibrated limits and their provenance.

    With unjudged_pairs, the calibrated Omega limit applies to the other pairs only and the
    file carries omega_limits_deg (0.0 for each pair not judged).
    """
    provenance = {'method': 'paper sec. 4.2: mean of test-trajectory minima',
                  'n_test_trajectories': cal.n_test, 'trajectories': cal.trajectories,
                  'det_jd_mean': round(cal.det_jd_mean, 6),
                  'omega_mean_deg': round(cal.omega_mean_deg, 6)}
    params: dict[str, typing.Any] = {
        'det_jd_limit': float(cal.det_jd_limit),
        'omega_limit_deg': float(cal.omega_limit_deg),
    }
    if unjudged_pairs:
        provenance['omega_over_pairs'] = [lab for lab in PAIRS_ORDER if lab not in unjudged_pairs]
        params['omega_limits_deg'] = [0.0 if lab in unjudged_pairs else float(cal.omega_limit_deg)
                                      for lab in PAIRS_ORDER]
    header = ('# Written by `python -m pr_singularity_monitor calibrate`: stop limits from the\n'
              f"# minima of {cal.n_test} test trajectories ({', '.join(cal.trajectories)}).\n")
    write_params_yaml(path, params, provenance, header)


def write_params_yaml(path: str | pathlib.Path, params: dict[str, typing.Any],
                      provenance: dict[str, typing.Any], header: str) -> None:
    """
    Write limits as the monitor's params file (keyed /**), provenance as calibration_source.

    The layout `--limits` of the offline tools and the monitor's --params-file read.
    """
    params = dict(params, calibration_source=json.dumps(provenance, sort_keys=True))
    data = {PARAMS_NODE: {'ros__parameters': params}}
    pathlib.Path(path).write_text(header + '# Load with: monitor --ros-args --params-file '
                                  'THIS_FILE\n' + yaml.safe_dump(data, sort_keys=True))


class LimitsFile(typing.NamedTuple):
    det_jd_limit: float
    omega_limit_deg: float
    n_test: int | None
    omega_limits_deg: tuple[float, ...] = ()   # per pair, 0 = not judged; () = scalar for all


def read_limits_yaml(path: str | pathlib.Path) -> LimitsFile:
    """Read limits (and n_test from calibration_source) from a monitor params file."""
    try:
        data = yaml.safe_load(pathlib.Path(path).read_text())
        key = next((k for k in (PARAMS_NODE, *LEGACY_PARAMS_NODES) if k in data), PARAMS_NODE)
        params = data[key]['ros__parameters']
        det, om = float(params['det_jd_limit']), float(params['omega_limit_deg'])
    except OSError as err:
        raise ValueError(f'cannot read limits file {path}: {err.strerror}') from err
    except (yaml.YAMLError, KeyError, TypeError, ValueError) as err:
        raise ValueError(f'{path} is not a monitor params file with det_jd_limit and '
                         f"omega_limit_deg under '{PARAMS_NODE}': ros__parameters") from err
    n_test = None
    source = params.get('calibration_source')
    if source:
        try:
            n_test = int(json.loads(source)['n_test_trajectories'])
        except (ValueError, KeyError, TypeError):
            n_test = None
    if not (math.isfinite(det) and math.isfinite(om) and det > 0 and om > 0):
        raise ValueError(f'{path}: limits must be finite and > 0')
    per_pair = params.get('omega_limits_deg') or ()
    try:
        per_pair = tuple(float(v) for v in per_pair)
    except (TypeError, ValueError) as err:
        raise ValueError(f'{path}: omega_limits_deg must be six numbers') from err
    if per_pair and len(per_pair) != 6:
        raise ValueError(f'{path}: omega_limits_deg must be six numbers, got {len(per_pair)}')
    return LimitsFile(det, om, n_test, per_pair)
