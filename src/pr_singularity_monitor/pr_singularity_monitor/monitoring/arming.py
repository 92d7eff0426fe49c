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
What the builders' stack is told: singularity_external_stop and singularity_ok from the latch.

Their reference generators latch external_stop on the first true and never clear it (ref_pose,
dmp_ref_gen, ...). The one state in which a true stop is withheld from them is the start-up stop
before anything was judged: no input since start and no latch restored from the state file (a
true there would end every run before it begins). The latch's `armed` flag tells that state
apart (decision.StopLatch): False only then. Every other stop goes out at once: a singular or bad
first sample, a stale input (the watchdog bounds the unjudged window after the first input by
the input timeouts), a stop after a reset (a reset never disarms), a restored latch, and the last
word on every exit. Pure logic, no ROS.
"""

from __future__ import annotations


def external_stop(stopped: bool, judged: bool, last_word: bool = False) -> bool:
    """Return singularity_external_stop: the latched stop once judged; True as the last word."""
    return last_word or (stopped and judged)


def ok_pin(stopped: bool, judged: bool, last_word: bool = False) -> bool:
    """Return singularity_ok (their sing_pin sense, true = OK): judged and not stopped."""
    return judged and not stopped and not last_word
