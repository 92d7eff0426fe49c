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
The builders' robot configurations (their config_params.yaml) as our geometry.

Their file holds, per robot (e.g. robot_3ups_rpu, robot_5p), `geometry: {N: [11 values]}` in
the order R1 R2 R3 ds beta_FB beta_FC Rm1 Rm2 Rm3 beta_MB beta_MC (m, rad) and one
`q_lim: {min: [4], max: [4]}` of actuator strokes (m). Their nodes take the 11-vector as the
parameter `robot_config_params`; a params file that holds only that vector is read too, and then
the strokes must be given (nothing of it says them). Their q_lim are their software limits
(their Saturator clamps references to them): the default strokes, overridable. No ROS imports.
"""

from __future__ import annotations

import dataclasses
import math
import pathlib
import typing

import yaml

from ..kinematics.geometry import Geometry, GeometryError

VECTOR_ORDER: tuple[str, ...] = ('R1', 'R2', 'R3', 'ds', 'beta_FB', 'beta_FC',
                                 'Rm1', 'Rm2', 'Rm3', 'beta_MB', 'beta_MC')
"""Field order of the builders' robot_config_params 11-vector (metres, radians)."""


class ConfigFileError(GeometryError):
    """Their file is unreadable, or lacks the robot or configuration asked for."""


def geometry_from_vector(vector: typing.Sequence[float], *, base: Geometry | None = None,
                         q_min: typing.Sequence[float] | None = None,
                         q_max: typing.Sequence[float] | None = None,
                         name: str | None = None) -> Geometry:
    """Our Geometry from their 11-vector; bounds not given come from base (default Table 1)."""
    values = list(vector)
    if len(values) != len(VECTOR_ORDER):
        raise GeometryError(f'robot_config_params needs {len(VECTOR_ORDER)} values '
                            f'({" ".join(VECTOR_ORDER)}), got {len(values)}')
    try:
        floats = [float(v) for v in values]
    except (TypeError, ValueError) as err:
        raise GeometryError(f'robot_config_params has a non-numeric value: {err}') from err
    base = base or Geometry.default()
    changes: dict[str, typing.Any] = dict(zip(VECTOR_ORDER, floats))
    if q_min is not None:
        changes['q_min'] = tuple(float(v) for v in q_min)
    if q_max is not None:
        changes['q_max'] = tuple(float(v) for v in q_max)
    changes['name'] = name or base.name
    return dataclasses.replace(base, **changes)


def read_config_file(path: str | pathlib.Path) -> dict[str, typing.Any]:
    """Parse the file into a mapping of robot names; ConfigFileError naming the file."""
    path = pathlib.Path(path)
    try:
        data = yaml.safe_load(path.read_text())
    except OSError as err:
        raise ConfigFileError(f'cannot read {path}: {err.strerror}') from err
    except yaml.YAMLError as err:
        mark = getattr(err, 'problem_mark', None)
        where = f' (line {mark.line + 1})' if mark is not None else ''
        problem = getattr(err, 'problem', None) or 'parse error'
        raise ConfigFileError(f'{path} is not valid YAML{where}: {problem}') from err
    if not isinstance(data, dict):
        raise ConfigFileError(f'{path}: not a mapping of robots')
    return data


def robots(data: dict[str, typing.Any]) -> dict[str, list[int]]:
    """Robot name -> its configuration numbers, for every entry that has a geometry table."""
    out: dict[str, list[int]] = {}
    for robot, entry in data.items():
        if isinstance(entry, dict) and isinstance(entry.get('geometry'), dict):
            out[str(robot)] = sorted(_config_number(k) for k in entry['geometry'])
    return out


def _config_number(key: typing.Any) -> int:
    try:
        return int(key)
    except (TypeError, ValueError):
        raise ConfigFileError(f'configuration key {key!r} is not a number') from None


def _what_it_has(data: dict[str, typing.Any]) -> str:
    listed = robots(data)
    if not listed:
        return 'the file has no robot with a geometry table'
    return 'the file has ' + '; '.join(
        f'{robot} configs {" ".join(str(n) for n in nums)}' for robot, nums in listed.items())


class Imported(typing.NamedTuple):
    """One imported build: the geometry, what it was imported from, where its strokes are from."""

    geometry: Geometry
    source: str            # e.g. 'config_params.yaml, robot_5p config 1'
    strokes_source: str    # e.g. 'q_lim of config_params.yaml, robot_5p' or '--strokes'


NO_STROKES = ('give --strokes Q13_MIN Q23_MIN Q33_MIN Q42_MIN Q13_MAX Q23_MAX Q33_MAX Q42_MAX '
              "(m); the 0.45-1.10 m of this project's Table 1 geometry are not this build's")
GIVEN = '--strokes given to import-geometry'


def import_geometry(path: str | pathlib.Path, robot: str, config: int) -> Geometry:
    """Geometry of one robot configuration of their file, strokes from the robot's q_lim."""
    return import_build(path, robot, config).geometry


def import_build(path: str | pathlib.Path, robot: str | None, config: int | None,
                 strokes: typing.Sequence[float] | None = None) -> Imported:
    """
    Import one build from their config_params.yaml, or from a params file of the 11-vector.

    strokes (q_min 4, q_max 4) override q_lim; without q_lim in the file they are required.
    """
    data = read_config_file(path)
    path = pathlib.Path(path)
    if not robots(data) and (vector := robot_config_params_of(data)) is not None:
        if not strokes:
            raise ConfigFileError(f'{path} holds robot_config_params only (no q_lim): '
                                  + NO_STROKES)
        name = (f'pr4dof-{robot}-config{config}' if robot and config is not None
                else f'pr4dof-{path.stem}')
        return _imported(path, vector, strokes[:4], strokes[4:], name,
                         f'{path.name} (robot_config_params)', GIVEN)
    if robot is None or config is None:
        raise ConfigFileError(f'{path}: --robot and --config are needed; {_what_it_has(data)}')
    entry = data.get(robot)
    if not isinstance(entry, dict) or not isinstance(entry.get('geometry'), dict):
        raise ConfigFileError(f'{path}: no robot {robot!r}; {_what_it_has(data)}')
    table = {_config_number(k): v for k, v in entry['geometry'].items()}
    if config not in table:
        raise ConfigFileError(f'{path}: {robot} has no config {config}; {_what_it_has(data)}')
    if strokes:
        q_min, q_max, origin = strokes[:4], strokes[4:], GIVEN
    else:
        limits = entry.get('q_lim') or {}
        q_min = limits.get('min') if isinstance(limits, dict) else None
        q_max = limits.get('max') if isinstance(limits, dict) else None
        if q_min is None or q_max is None:
            raise ConfigFileError(f'{path}: {robot} has no q_lim min/max (the actuator '
                                  f'strokes): {NO_STROKES}')
        origin = f'q_lim of {path.name}, {robot}'
    return _imported(path, table[config], q_min, q_max, f'pr4dof-{robot}-config{config}',
                     f'{path.name}, {robot} config {config}', origin)


def _imported(path: pathlib.Path, vector: typing.Any, q_min: typing.Any, q_max: typing.Any,
              name: str, source: str, origin: str) -> Imported:
    try:
        geometry = geometry_from_vector(vector, q_min=q_min, q_max=q_max, name=name)
    except (GeometryError, TypeError, ValueError) as err:
        raise ConfigFileError(f'{path}: {source}: {err}') from err
    return Imported(geometry, source, origin)


def robot_config_params_of(data: typing.Any) -> list[typing.Any] | None:
    """
    Return the robot_config_params vector of a params file (any node key), or None.

    ConfigFileError when the file holds two different vectors.
    """
    found: list[list[typing.Any]] = []

    def visit(node: typing.Any) -> None:
        if isinstance(node, dict):
            if isinstance(node.get('robot_config_params'), list):
                found.append(node['robot_config_params'])
            for value in node.values():
                visit(value)

    visit(data)
    distinct = [v for k, v in enumerate(found) if v not in found[:k]]
    if len(distinct) > 1:
        raise ConfigFileError(f'{len(distinct)} different robot_config_params in one file')
    return distinct[0] if distinct else None


def geometry_yaml(geometry: Geometry, source: str,
                  strokes_source: str = 'its q_lim') -> str:
    """Our geometry-file text (layout of the shipped geometry.yaml) for a geometry."""
    g = geometry

    def deg(value: float) -> float:
        return round(math.degrees(value), 10)

    data = {
        'name': g.name,
        'base': {'R1': g.R1, 'R2': g.R2, 'R3': g.R3, 'beta_FB_deg': deg(g.beta_FB),
                 'beta_FC_deg': deg(g.beta_FC), 'ds': g.ds},
        'platform': {'Rm1': g.Rm1, 'Rm2': g.Rm2, 'Rm3': g.Rm3, 'beta_MB_deg': deg(g.beta_MB),
                     'beta_MC_deg': deg(g.beta_MC)},
        'limits': {'q_min': list(g.q_min), 'q_max': list(g.q_max),
                   'strokes_source': strokes_source, 'z_min': g.z_min,
                   'theta_max_deg': deg(g.theta_max), 'psi_max_deg': deg(g.psi_max)},
    }
    head = (f'# Imported from {source}. Angles converted from rad to deg; strokes from '
            f'{strokes_source}.\n# z_min, theta_max_deg and psi_max_deg are this project '
            'defaults (their file has none).\n'
            '# det_jd (m^2) limits belong to this build: calibrate them for it.\n')
    return head + yaml.safe_dump(data, sort_keys=False)
