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
The governor's step in the compiled core, behind Governor's interface (`core: compiled`).

pr_singularity_core/governor.hpp is the same step; core.py stays the reference, and
test_governor_compiled.py holds the two equal to a stated tolerance over whole sequences.
"""

from __future__ import annotations

import dataclasses
import typing

from .config import GovernorConfig
from .core import check_lengths, Governor, GovernorOutput, Mode


class CompiledGovernor:
    """Governor's start / step / started / mode, one C++ call per step."""

    def __init__(self, kin: typing.Any, config: GovernorConfig, q_min: typing.Sequence[float],
                 q_max: typing.Sequence[float]) -> None:
        sm = config.stroke_margin_m
        if any(lo + sm >= hi - sm for lo, hi in zip(q_min, q_max)):
            raise ValueError('stroke_margin_m leaves no stroke')
        self.config = config
        fields = {f.name: getattr(config, f.name) for f in dataclasses.fields(config)
                  if f.name != 'limits'}
        fields.update(det_jd_limit=float(config.limits.det_jd_limit),
                      pair_limits=[float(v) for v in config.limits.pair_limits])
        self._impl = kin.module.Governor(kin.base, kin.plat, fields,
                                         [float(v) for v in q_min], [float(v) for v in q_max])

    @property
    def started(self) -> bool:
        return self._impl.started

    @property
    def mode(self) -> Mode:
        return Mode(self._impl.mode)

    def start(self, q: typing.Sequence[float], pose: typing.Sequence[float]) -> None:
        """Start where the robot is: q and its pose (the branch and assembly mode to keep)."""
        self._impl.start([float(v) for v in q], [float(v) for v in pose])

    def step(self, q_ref: typing.Sequence[float], pose_ref: typing.Sequence[float] | None = None,
             q_meas: typing.Sequence[float] | None = None, hold: str = '') -> GovernorOutput:
        """Return the command for this reference sample (see Governor.step)."""
        if self._impl.started:
            check_lengths(q_ref, pose_ref, q_meas, hold)
        q, mode, reason, dev, r_ref, r_cmd, margin, ref_safe = self._impl.step(
            q_ref, pose_ref, q_meas, hold)
        return GovernorOutput(q, Mode(mode), reason, dev, r_ref, r_cmd, margin, ref_safe)


def make_governor(kin: typing.Any, config: GovernorConfig, q_min: typing.Sequence[float],
                  q_max: typing.Sequence[float]) -> Governor | CompiledGovernor:
    """Make the compiled step where kin is the compiled core's arithmetic, else the Python one."""
    kind = CompiledGovernor if getattr(kin, 'name', '') == 'compiled' else Governor
    return kind(kin, config, q_min, q_max)
