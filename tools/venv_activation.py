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

"""Make the venv's own activate script set every path colcon, ament and CMake need.

The venv is the ROS 2 Jazzy underlay (the PyPI wheels install ament's share/ and CMake configs
into it), so `colcon build` needs AMENT_PREFIX_PATH and CMAKE_PREFIX_PATH to name it, or rosidl
stops with "No 'rosidl_typesupport_c' found". This appends one marked block to bin/activate
(bash, zsh, dash): after `. .venv/bin/activate` the README's colcon line runs as printed.
Idempotent (the block is replaced, never added twice); `deactivate` restores both variables.
"""

from __future__ import annotations

import pathlib
import sys

BEGIN = '# >>> pr-singularity-monitor: the venv is the ROS 2 underlay prefix >>>'
END = '# <<< pr-singularity-monitor <<<'
BLOCK = f"""{BEGIN}
# written by make setup (tools/venv_activation.py): colcon, ament and CMake find the ROS 2
# packages installed in this venv; deactivate restores the two variables
_PSM_OLD_AMENT_PREFIX_PATH="${{AMENT_PREFIX_PATH-}}"
_PSM_OLD_CMAKE_PREFIX_PATH="${{CMAKE_PREFIX_PATH-}}"
case ":${{AMENT_PREFIX_PATH-}}:" in
    *":$VIRTUAL_ENV:"*) ;;
    *) export AMENT_PREFIX_PATH="$VIRTUAL_ENV${{AMENT_PREFIX_PATH:+:$AMENT_PREFIX_PATH}}" ;;
esac
case ":${{CMAKE_PREFIX_PATH-}}:" in
    *":$VIRTUAL_ENV:"*) ;;
    *) export CMAKE_PREFIX_PATH="$VIRTUAL_ENV${{CMAKE_PREFIX_PATH:+:$CMAKE_PREFIX_PATH}}" ;;
esac
_psm_restore_prefixes () {{
    if [ -n "$_PSM_OLD_AMENT_PREFIX_PATH" ]; then
        export AMENT_PREFIX_PATH="$_PSM_OLD_AMENT_PREFIX_PATH"
    else
        unset AMENT_PREFIX_PATH
    fi
    if [ -n "$_PSM_OLD_CMAKE_PREFIX_PATH" ]; then
        export CMAKE_PREFIX_PATH="$_PSM_OLD_CMAKE_PREFIX_PATH"
    else
        unset CMAKE_PREFIX_PATH
    fi
    unset _PSM_OLD_AMENT_PREFIX_PATH _PSM_OLD_CMAKE_PREFIX_PATH
}}
{END}
"""
HOOK = '    _psm_restore_prefixes 2>/dev/null || true\n'
"""Called first thing in the venv's deactivate() (a line this script inserts)."""


def install(venv: pathlib.Path) -> None:
    """Write the block into venv/bin/activate, and the restore call into its deactivate."""
    path = venv / 'bin' / 'activate'
    text = path.read_text()
    if BEGIN in text:
        text = text[:text.index(BEGIN)] + text[text.index(END) + len(END) + 1:]
    if HOOK not in text:
        marker = 'deactivate () {\n'
        if marker not in text:
            raise SystemExit(f'{path}: no deactivate () function to hook')
        text = text.replace(marker, marker + HOOK, 1)
    path.write_text(text.rstrip('\n') + '\n\n' + BLOCK)


if __name__ == '__main__':
    install(pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else '.venv'))
