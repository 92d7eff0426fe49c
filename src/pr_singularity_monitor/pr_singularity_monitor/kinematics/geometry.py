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
Geometry of a 3UPS+RPU robot: Table 1 parameters, attachment points and workspace bounds.

Attachment points follow from expanding eq. (15) (see the README's conventions): base frame
O_f with z up, mobile frame O_m on the platform plane z_M = 0.
"""

from __future__ import annotations

import dataclasses
import functools
import importlib.resources
import math
import pathlib
from typing import Any

import numpy as np
import yaml

GEOMETRY_RESOURCE = 'geometry.yaml'


class GeometryError(ValueError):
    """A geometry file is missing, malformed or physically meaningless."""


@dataclasses.dataclass(frozen=True)
class Geometry:
    """Table 1 parameters (m, rad) and the bounds that define a reachable pose."""

    R1: float
    R2: float
    R3: float
    beta_FB: float
    beta_FC: float
    ds: float
    Rm1: float
    Rm2: float
    Rm3: float
    beta_MB: float
    beta_MC: float
    q_min: tuple[float, float, float, float] = (0.45, 0.45, 0.45, 0.45)
    q_max: tuple[float, float, float, float] = (1.10, 1.10, 1.10, 1.10)
    z_min: float = 0.05
    theta_max: float = math.radians(60.0)
    psi_max: float = math.radians(90.0)
    name: str = 'custom'

    def __post_init__(self) -> None:
        scalars = {f.name: getattr(self, f.name) for f in dataclasses.fields(self)
                   if f.name not in ('q_min', 'q_max', 'name')}
        for key, value in scalars.items():
            if not math.isfinite(value):
                raise GeometryError(f'geometry parameter {key} is not finite: {value}')
        for key in ('R1', 'R2', 'R3', 'Rm1', 'Rm2', 'Rm3', 'theta_max', 'psi_max'):
            if scalars[key] <= 0.0:
                raise GeometryError(f'geometry parameter {key} must be > 0, got {scalars[key]}')
        if scalars['ds'] < 0.0:
            # ds = 0 (limb 4's R joint at O_f) is a real build: the builders' configs 0 and 3.
            raise GeometryError(f"geometry parameter ds must be >= 0, got {scalars['ds']}")
        if len(self.q_min) != 4 or len(self.q_max) != 4:
            raise GeometryError('q_min and q_max need 4 values (q13, q23, q33, q42)')
        for lo, hi in zip(self.q_min, self.q_max):
            if not (math.isfinite(lo) and math.isfinite(hi) and 0.0 < lo < hi):
                raise GeometryError(f'actuator stroke [{lo}, {hi}] must satisfy 0 < q_min < q_max')

    @property
    def base_points(self) -> np.ndarray:
        """A0, B0, C0, D0 in O_f (4, 3), metres."""
        return np.array([
            [-self.R1, 0.0, 0.0],
            [self.R2 * math.cos(self.beta_FB), self.R2 * math.sin(self.beta_FB), 0.0],
            [self.R3 * math.cos(self.beta_FC), -self.R3 * math.sin(self.beta_FC), 0.0],
            [self.ds, 0.0, 0.0],
        ])

    @property
    def platform_points(self) -> np.ndarray:
        """A1, B1, C1 and O_m in the mobile frame (4, 3), metres; limb 4 ends at O_m."""
        return np.array([
            [-self.Rm1, 0.0, 0.0],
            [self.Rm2 * math.cos(self.beta_MB), self.Rm2 * math.sin(self.beta_MB), 0.0],
            [self.Rm3 * math.cos(self.beta_MC), -self.Rm3 * math.sin(self.beta_MC), 0.0],
            [0.0, 0.0, 0.0],
        ])

    @classmethod
    def from_mapping(cls, data: Any) -> Geometry:
        """Build from the parsed YAML layout of config/geometry.yaml."""
        if not isinstance(data, dict):
            raise GeometryError('geometry file must hold a mapping')
        try:
            base, plat = data['base'], data['platform']
            limits = data.get('limits', {}) or {}
            kwargs: dict[str, Any] = {
                'R1': float(base['R1']), 'R2': float(base['R2']), 'R3': float(base['R3']),
                'beta_FB': math.radians(float(base['beta_FB_deg'])),
                'beta_FC': math.radians(float(base['beta_FC_deg'])),
                'ds': float(base['ds']),
                'Rm1': float(plat['Rm1']), 'Rm2': float(plat['Rm2']), 'Rm3': float(plat['Rm3']),
                'beta_MB': math.radians(float(plat['beta_MB_deg'])),
                'beta_MC': math.radians(float(plat['beta_MC_deg'])),
                'name': str(data.get('name', 'custom')),
            }
            if 'q_min' in limits:
                kwargs['q_min'] = tuple(float(v) for v in limits['q_min'])
            if 'q_max' in limits:
                kwargs['q_max'] = tuple(float(v) for v in limits['q_max'])
            if 'z_min' in limits:
                kwargs['z_min'] = float(limits['z_min'])
            if 'theta_max_deg' in limits:
                kwargs['theta_max'] = math.radians(float(limits['theta_max_deg']))
            if 'psi_max_deg' in limits:
                kwargs['psi_max'] = math.radians(float(limits['psi_max_deg']))
        except (KeyError, TypeError) as err:
            raise GeometryError(f'geometry file lacks or mistypes {err}') from err
        except ValueError as err:
            raise GeometryError(f'geometry file has a non-numeric value: {err}') from err
        return cls(**kwargs)

    @classmethod
    def from_yaml(cls, path: str | pathlib.Path) -> Geometry:
        """Load a geometry file; raises GeometryError with the file name on any problem."""
        path = pathlib.Path(path)
        try:
            data = yaml.safe_load(path.read_text())
        except OSError as err:
            raise GeometryError(f'cannot read geometry file {path}: {err.strerror}') from err
        except yaml.YAMLError as err:
            raise GeometryError(f'geometry file {path} is not valid YAML: {err}') from err
        try:
            return cls.from_mapping(data)
        except GeometryError as err:
            raise GeometryError(f'{path}: {err}') from err

    @classmethod
    def default(cls) -> Geometry:
        """Table 1 of the paper, from the geometry file shipped in the package (parsed once)."""
        return _default_geometry()


@functools.lru_cache(maxsize=1)
def _default_geometry() -> Geometry:
    text = importlib.resources.files(__package__).joinpath(GEOMETRY_RESOURCE).read_text()
    return Geometry.from_mapping(yaml.safe_load(text))
