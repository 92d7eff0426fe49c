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
The singularity governor: the reference in, an admissible command out, one sample at a time.

Pure Python, no ROS: config.py (parameters and their checks), margin.py (the per-index
gradients and the safety margin from noise, clearance, tracking error and braking),
core.py (the modes and the step), compiled.py (the same step in the compiled core).
docs/governor.md has the rule and its derivation.
"""

from .compiled import CompiledGovernor, make_governor
from .config import GovernorConfig
from .core import Governor, GovernorOutput, Mode

__all__ = ['CompiledGovernor', 'Governor', 'GovernorConfig', 'GovernorOutput', 'Mode',
           'make_governor']
