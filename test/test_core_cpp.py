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
The C++ core's own test target and its example CMake consumer, as installed by colcon.

core_selftest checks the library against identities and finite differences (no Python in the
loop); singularity_example is built by a separate package through find_package, as a builders'
C++ node would use the headers.
"""

from __future__ import annotations

import os
import pathlib
import subprocess

import pytest


def _installed(package: str, name: str) -> pathlib.Path:
    for prefix in os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep):
        path = pathlib.Path(prefix) / 'lib' / package / name
        if path.is_file():
            return path
    pytest.fail(f'{package}/{name} is not installed: run make setup')


def test_selftest_binary_passes():
    out = subprocess.run([str(_installed('pr_singularity_core', 'core_selftest'))],
                         capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stdout + out.stderr
    assert out.stdout.startswith('ok: '), out.stdout
    assert int(out.stdout.split()[1]) > 1000          # every check ran


def test_example_consumer_runs_and_agrees_with_python():
    """The example's printed indices of a pose match the Python reference's to its digits."""
    from pr_singularity_monitor.kinematics import Robot

    pose = (0.05, 0.72, 0.2, -0.3)
    out = subprocess.run([str(_installed('pr_singularity_core_example', 'singularity_example')),
                          *map(repr, pose)], capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stdout + out.stderr
    words = out.stdout.split()
    ind = Robot.default().single.indices(*pose)
    assert float(words[1]) == pytest.approx(ind.det_jd, abs=1e-9)
    assert float(words[3]) == pytest.approx(ind.omega_min_deg, abs=1e-6)
    assert words[5] == f'{ind.dominant_pair[0]}{ind.dominant_pair[1]}'
