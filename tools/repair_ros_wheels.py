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

"""Repair the ROS 2 Jazzy PyPI wheels' CMake exports so colcon can build against the venv.

The wheels' exported targets (share/*/cmake/*rosidl_generator_py*Export.cmake) name include
directories of the machine that built them (/opt/python/cp311-cp311/...). CMake's generate step
fails on a missing include directory, so each such path is rewritten to this interpreter's
include directory and to the venv's numpy include directory. Idempotent; needs no root.
"""

from __future__ import annotations

import pathlib
import sys
import sysconfig

import numpy

BUILD_PREFIX = '/opt/python/cp311-cp311'
BUILD_PY_INCLUDE = f'{BUILD_PREFIX}/include/python3.11'
BUILD_NUMPY_INCLUDE = f'{BUILD_PREFIX}/lib/python3.11/site-packages/numpy/_core/include'


def repair(prefix: pathlib.Path) -> int:
    """Rewrite the build-machine paths in every exported CMake file below prefix/share."""
    replacements = {
        BUILD_NUMPY_INCLUDE: numpy.get_include(),
        BUILD_PY_INCLUDE: sysconfig.get_paths()['include'],
    }
    changed = 0
    for path in sorted((prefix / 'share').glob('*/cmake/*.cmake')):
        text = path.read_text()
        if BUILD_PREFIX not in text:
            continue
        new = text
        for old, repl in replacements.items():
            new = new.replace(old, repl)
        if new != text:
            path.write_text(new)
            changed += 1
    return changed


def main() -> int:
    prefix = pathlib.Path(sys.prefix)
    for include in (sysconfig.get_paths()['include'], numpy.get_include()):
        if not pathlib.Path(include).is_dir():
            print(f'repair_ros_wheels: include directory {include} does not exist',
                  file=sys.stderr)
            return 1
    changed = repair(prefix)
    print(f"repair_ros_wheels: rewrote {changed} CMake export file(s) under {prefix / 'share'}")
    return 0


if __name__ == '__main__':
    sys.exit(main())
