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
What sits between the reference and the controller: one `step(reference, measurement)` a tick.

`none` passes the reference through; `scaling` slows the reference's progress as MoveIt Servo
does near a singularity; `evader` and `evader-paper` are the builders' SingEvader re-implemented
from its documented behaviour (their limits, and the paper's); `governor` is ours (governor/).
Pure Python, no ROS.
"""

from __future__ import annotations

import typing

from .base import Command, Contender, Context, PassThrough, RefSample
from .evader import Evader
from .governor import GovernorContender
from .scaling import Scaling

FACTORIES: dict[str, typing.Callable[[Context], Contender]] = {
    'none': PassThrough,
    'scaling': Scaling,
    'evader': lambda ctx: Evader(ctx, omega_limit_deg=2.0, det_jd_limit=0.015),
    'evader-paper': lambda ctx: Evader(ctx, omega_limit_deg=1.80, det_jd_limit=0.015),
    'governor': GovernorContender,
}
"""Contenders by name (make)."""


def make(name: str, ctx: Context) -> Contender:
    """Make a new contender by name; ValueError naming the known ones."""
    if name not in FACTORIES:
        raise ValueError(f"unknown contender {name!r}; known: {', '.join(FACTORIES)}")
    return FACTORIES[name](ctx)


__all__ = ['Command', 'Context', 'Contender', 'FACTORIES', 'PassThrough', 'RefSample', 'make']
