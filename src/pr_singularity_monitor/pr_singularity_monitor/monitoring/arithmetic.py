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
The seam between the monitor's rules and its per-sample arithmetic.

One object with the calls MonitorCore makes per sample (pose conversion, indices, branch
tracking, escape_q, the approach sums; inverse kinematics for seeding), in plain Python floats
(the reference) or in the compiled C++ core (pr_singularity_core). The decision logic, latch and
stamp rules stay in Python and are shared; only these numbers come from one side or the other,
and test_core_equivalence holds them equal.
"""

from __future__ import annotations

import importlib
import math
import typing

from .approach import Approach, ApproachConfig
from .floats import MeasuredPose, Pose, PoseConverter, track, Tracked
from .pose_input import InputError, Transform
from ..kinematics.closed_form import leg_rows
from ..kinematics.gradients import escape
from ..kinematics.single import SingleIndices

CORES = ('compiled', 'python')
"""Values of the node parameter `core`; the first is the default."""
COMPILED_MODULE = 'pr_singularity_core'


class CoreUnavailable(RuntimeError):
    """core: compiled was asked for and the compiled module cannot be imported."""


def load_compiled() -> typing.Any:
    """Import the compiled module; CoreUnavailable (with the import error) when missing."""
    try:
        return importlib.import_module(COMPILED_MODULE)
    except ImportError as err:
        raise CoreUnavailable(
            f'the compiled core ({COMPILED_MODULE}) cannot be imported: {err}; build it with '
            '`make setup` or set the parameter core to python') from err


class PythonArithmetic:
    """The reference: plain Python floats (kinematics/single.py, gradients.py, floats.py)."""

    name = 'python'

    def __init__(self, base: typing.Sequence, plat: typing.Sequence,
                 mocap_to_base: Transform, body_to_platform: Transform) -> None:
        from ..kinematics.single import SinglePose

        self.single = SinglePose(base, plat)
        self.converter = PoseConverter(mocap_to_base, body_to_platform)

    def convert(self, *values: float) -> MeasuredPose:
        """Convert a mocap position + quaternion to a robot pose; InputError if bad."""
        return self.converter.convert(*values)

    def inverse(self, pose: Pose) -> tuple:
        """Return the four actuator lengths of pose (m): the inverse kinematics."""
        return tuple(leg_rows(math, self.single.base, self.single.plat, *pose)[1])

    def indices(self, x: float, z: float, theta: float, psi: float,
                legs: tuple | None = None) -> SingleIndices:
        """Return the closed-form indices of one pose (legs: of this pose, from track)."""
        return self.single.indices(x, z, theta, psi, legs)

    def track(self, start: Pose, q: typing.Sequence[float], iterations: int) -> Tracked:
        """Run Newton on q(X) = q from start (the branch tracker's step)."""
        return track(self.single.base, self.single.plat, start, q, iterations)

    def escape_q(self, pose: Pose, det_jd_limit: float, omega_limit_deg: float,
                 known: SingleIndices) -> tuple:
        """Return the unit actuator direction out of the binding index (known: of pose)."""
        return escape(self.single.base, self.single.plat, pose, det_jd_limit, omega_limit_deg,
                      known).escape_q

    def approach(self, config: ApproachConfig, warn_margin: float) -> Approach:
        """Make a new approach tracker (speed scale, time to limit)."""
        return Approach(config, warn_margin)


class CompiledApproach:
    """Approach's interface over the compiled running sums."""

    def __init__(self, module: typing.Any, config: ApproachConfig, warn_margin: float) -> None:
        self.config = config
        self.warn_margin = warn_margin
        self._impl = module.Approach(warn_margin, config.leaving_multiplier,
                                     config.velocity_window_s, config.prediction_horizon_s)
        self.update = self._impl.update
        self.predicted = self._impl.predicted
        self.clear = self._impl.clear

    @property
    def scale(self) -> float:
        """Return the speed scale of the last update."""
        return self._impl.scale


class CompiledArithmetic:
    """The same five calls in the compiled C++ core, same order of operations."""

    name = 'compiled'

    def __init__(self, base: typing.Sequence, plat: typing.Sequence,
                 mocap_to_base: Transform, body_to_platform: Transform) -> None:
        import numpy as np

        self.module = load_compiled()
        self.base = np.asarray(base, dtype=float)          # (4, 3): what the governor's
        self.plat = np.asarray(plat, dtype=float)          # compiled step is built from
        self._core = self.module.Core(self.base, self.plat)
        self.quat_norm_tol = PoseConverter(mocap_to_base, body_to_platform).quat_norm_tol
        self._converter = self.module.PoseConverter(
            np.asarray(mocap_to_base.rotation, dtype=float),
            np.asarray(mocap_to_base.translation, dtype=float),
            np.asarray(body_to_platform.rotation, dtype=float),
            np.asarray(body_to_platform.translation, dtype=float), self.quat_norm_tol)
        self._indices = self._core.indices
        self._track = self._core.track
        self._escape = self._core.escape

    def convert(self, *values: float) -> MeasuredPose:
        """
        Convert a mocap position + quaternion to a robot pose; InputError if bad.

        The messages are the reference's.
        """
        code, norm, pose, y_offset, off = self._converter.convert(*values)
        if code == 1:
            raise InputError('pose has a NaN or infinite value')
        if code:
            raise InputError(f'pose quaternion norm {norm:.4f} is not 1 '
                             f'(tolerance {self.quat_norm_tol})')
        return MeasuredPose(pose, y_offset, off)

    def inverse(self, pose: Pose) -> tuple:
        """Return the four actuator lengths of pose (m): the inverse kinematics."""
        return self._core.inverse(*pose)

    def indices(self, x: float, z: float, theta: float, psi: float,
                legs: tuple | None = None) -> SingleIndices:
        """Return the closed-form indices of one pose (legs are recomputed: same numbers)."""
        return SingleIndices._make(self._indices(x, z, theta, psi))

    def track(self, start: Pose, q: typing.Sequence[float], iterations: int) -> Tracked:
        """Run Newton on q(X) = q from start; legs stay in C++ (None here)."""
        return Tracked._make(self._track(start, q, iterations, 1e-11))

    def escape_q(self, pose: Pose, det_jd_limit: float, omega_limit_deg: float,
                 known: SingleIndices) -> tuple:
        """
        Return the unit actuator direction out of the binding index.

        The C++ side recomputes the indices of pose, which are `known`'s numbers (the same
        closed form).
        """
        return self._escape(pose[0], pose[1], pose[2], pose[3], det_jd_limit,
                            omega_limit_deg)[3]

    def approach(self, config: ApproachConfig, warn_margin: float) -> CompiledApproach:
        """Make a new approach tracker (speed scale, time to limit) on the compiled sums."""
        return CompiledApproach(self.module, config, warn_margin)


def arithmetic(core: str, base: typing.Sequence, plat: typing.Sequence,
               mocap_to_base: Transform | None = None,
               body_to_platform: Transform | None = None) -> PythonArithmetic | CompiledArithmetic:
    """Return the arithmetic of `core` ('compiled' or 'python'); CoreUnavailable, ValueError."""
    if core not in CORES:
        raise ValueError(f"core must be one of {', '.join(CORES)}, got {core!r}")
    kind = CompiledArithmetic if core == 'compiled' else PythonArithmetic
    return kind(base, plat, mocap_to_base or Transform.identity(),
                body_to_platform or Transform.identity())
