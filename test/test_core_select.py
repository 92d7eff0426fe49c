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
The node parameter `core`: compiled (the default) or python.

The node says which it uses, and refuses to start (ConfigError, exit 1) when the compiled module
cannot be imported unless it is told core: python. Either core runs the same rules
(test_failsafe_stateful runs both).
"""

from __future__ import annotations

import os
import pathlib
import selectors
import subprocess
import time

from pr_singularity_monitor.bench.benchmarks import stop_process
from pr_singularity_monitor.errors import ConfigError
from pr_singularity_monitor.monitoring import arithmetic
from pr_singularity_monitor.nodes.monitor import MonitorNode
import pytest
from rosutil import overrides, WAIT_S
from test_cli_indices import installed_tool


def _node(ros_context, tmp_path: pathlib.Path, **params) -> MonitorNode:
    return MonitorNode(context=ros_context, parameter_overrides=overrides(
        {'state_file': str(tmp_path / 'state.json'), **params}))


def test_compiled_is_the_default(ros_context, tmp_path) -> None:
    node = _node(ros_context, tmp_path)
    try:
        assert node.core.config.core == 'compiled'
        assert node.core.arith.name == 'compiled'
        assert type(node.core.approach).__name__ == 'CompiledApproach'
    finally:
        node.destroy_node()


def test_python_core_on_request(ros_context, tmp_path) -> None:
    node = _node(ros_context, tmp_path, core='python')
    try:
        assert node.core.arith.name == 'python'
    finally:
        node.destroy_node()


def test_unknown_core_is_refused(ros_context, tmp_path) -> None:
    with pytest.raises(ConfigError, match='core must be one of compiled, python'):
        _node(ros_context, tmp_path, core='fortran')


def test_missing_compiled_module_is_refused_unless_python(ros_context, tmp_path,
                                                          monkeypatch) -> None:
    monkeypatch.setattr(arithmetic, 'COMPILED_MODULE', 'pr_singularity_core_not_built')
    with pytest.raises(ConfigError, match='compiled core .* cannot be imported'):
        _node(ros_context, tmp_path)
    node = _node(ros_context, tmp_path, core='python')
    node.destroy_node()


def _run(tmp_path: pathlib.Path, env: dict, *params: str) -> tuple[int | None, str]:
    """
    Start the installed monitor until it exits or logs its start-up line (at most WAIT_S).

    Returns (exit code, or None while it runs; its output so far); the process is stopped.
    """
    proc = subprocess.Popen([str(installed_tool('monitor')), '--ros-args',
                             '-p', f"state_file:={tmp_path / 'state.json'}", *params],
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=env)
    out, end = [], time.monotonic() + WAIT_S     # bounds the start-up (or the exit) only
    with selectors.DefaultSelector() as sel:
        sel.register(proc.stdout, selectors.EVENT_READ)
        while time.monotonic() < end:
            if sel.select(timeout=0.1):
                line = proc.stdout.readline()
                if not line:
                    break                                 # exited
                out.append(line)
                if 'monitoring ' in line:
                    break                                 # started
    started = any('monitoring ' in line for line in out)
    code = None if started else proc.wait(timeout=WAIT_S)   # its output ended: exiting
    stop_process(proc)
    return code, ''.join(out)


def test_process_logs_its_core_and_exits_1_without_the_module(tmp_path) -> None:
    """
    Shadow the compiled module with one that fails to import: exit 1, unless core python.

    As on a machine where it was never built: exit 1 with the reason; with core:=python the
    node runs and says so.
    """
    shadow = tmp_path / 'shadow'
    shadow.mkdir()
    (shadow / 'pr_singularity_core.py').write_text("raise ImportError('not built here')\n")
    env = {**os.environ, 'PYTHONPATH': f"{shadow}{os.pathsep}{os.environ.get('PYTHONPATH', '')}"}
    code, out = _run(tmp_path, env)
    assert code == 1, out
    assert 'cannot be imported' in out and 'not built here' in out, out
    code, out = _run(tmp_path, env, '-p', 'core:=python')
    assert code is None, out                     # still running: it started
    assert 'core python' in out, out
    code, out = _run(tmp_path, dict(os.environ))
    assert code is None and 'core compiled' in out, out
