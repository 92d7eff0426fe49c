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
The builders' own singularity thresholds (their pr_bringup/config/sing.yaml).

Per robot: `lmin_FJac: {N: value}` (|det(dq/dX)|, m^2: our det_jd) and `lmin_Ang_OTS: {N:
value}` (deg, the smallest angle between OTS) per configuration, which their launch files pass
to their evaders. 0 means their evader is off: no threshold exists for that build. No ROS.
"""

from __future__ import annotations

import pathlib
import typing

from .pr4dof_config import ConfigFileError, read_config_file

KEYS = ('lmin_FJac', 'lmin_Ang_OTS')


class SingLimits(typing.NamedTuple):
    """Their two thresholds of one robot and configuration, and where they were read."""

    det_jd_limit: float        # lmin_FJac, m^2
    omega_limit_deg: float     # lmin_Ang_OTS, deg
    file: str
    robot: str
    config: int


def read_sing(path: str | pathlib.Path, robot: str, config: int) -> SingLimits:
    """Their thresholds for one build; ConfigFileError naming what the file holds otherwise."""
    path = pathlib.Path(path)
    data = read_config_file(path)
    entry = data.get(robot)
    if not isinstance(entry, dict) or not all(isinstance(entry.get(k), dict) for k in KEYS):
        have = [str(r) for r, e in data.items()
                if isinstance(e, dict) and all(isinstance(e.get(k), dict) for k in KEYS)]
        raise ConfigFileError(f'{path}: no {robot!r} with {" and ".join(KEYS)}; it has '
                              f'{", ".join(have) or "none"}')
    values = []
    for key in KEYS:
        table = {_number(k, path): v for k, v in entry[key].items()}
        if config not in table:
            raise ConfigFileError(f'{path}: {robot} {key} has no config {config} (it has '
                                  f'{" ".join(str(n) for n in sorted(table))})')
        try:
            values.append(float(table[config]))
        except (TypeError, ValueError) as err:
            raise ConfigFileError(f'{path}: {robot} {key} {config} is not a number') from err
    return SingLimits(values[0], values[1], path.name, robot, config)


def _number(key: typing.Any, path: pathlib.Path) -> int:
    try:
        return int(key)
    except (TypeError, ValueError):
        raise ConfigFileError(f'{path}: configuration key {key!r} is not a number') from None
