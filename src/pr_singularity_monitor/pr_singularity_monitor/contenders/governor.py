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

"""`governor`: the singularity governor (governor/) as a contender of the simulator."""

from __future__ import annotations

import typing

from .base import Command, Context, RefSample
from ..governor import GovernorConfig, make_governor, Mode


class GovernorContender:
    """The governor, started where the robot starts (the reference's first row)."""

    name = 'governor'

    def __init__(self, ctx: Context, config: GovernorConfig | None = None) -> None:
        self.governor = make_governor(ctx.kin, config or GovernorConfig(limits=ctx.limits),
                                      ctx.q_min, ctx.q_max)
        self.last: typing.Any = None

    def step(self, ref: RefSample, meas: typing.Any) -> Command:
        if not self.governor.started:
            self.governor.start(ref.q, ref.pose)
        out = self.last = self.governor.step(ref.q, ref.pose,
                                             None if meas is None else meas.q)
        # the reference's row is reached only where the command is the reference
        progress = float(ref.k) if out.mode == Mode.FOLLOWING else -1.0
        return Command(out.q, out.mode.name.lower(), progress)
