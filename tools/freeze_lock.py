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

"""Print the lock file: every distribution of this interpreter that pip installed from a wheel.

`pip freeze` also lists the egg-info folders that the ROS wheels carry inside them (one per ROS
Python package, e.g. actionlib_msgs); those are not installable distributions, so only
.dist-info metadata counts here.
"""

from __future__ import annotations

import importlib.metadata
import sys

HEADER = "# Generated from requirements.in by 'make lock'. Do not edit by hand."


def main() -> int:
    pins = set()
    for dist in importlib.metadata.distributions():
        path = getattr(dist, '_path', None)
        if path is None or not str(path).endswith('.dist-info'):
            continue
        pins.add(f"{dist.metadata['Name']}=={dist.version}")
    print(HEADER)
    for pin in sorted(pins, key=str.lower):
        print(pin)
    return 0


if __name__ == '__main__':
    sys.exit(main())
