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

"""Shared fixtures: the default robot and reproducible random poses inside the workspace."""

from __future__ import annotations

import os
import random

import numpy as np
from pr_singularity_monitor.kinematics import Robot
import pytest


_DOMAIN_LOCKS: list = []


def private_domain_id() -> str:
    """
    Choose a ROS domain (10-100) that no other run of this suite on this machine holds.

    Several runs of the suite at once (engineers sharing a machine, a load run beside a test
    run) each took a random domain; two on the same one hear each other's monitors (a test
    that asserts nothing was published then sees another run's stops). Each run holds an
    exclusive flock on <tmp>/pr-singularity-monitor-ros-domain-<id>.lock for its lifetime (the
    lock goes with the process, however it ends); the first free id, in an order drawn from the
    pid, is this run's. Should no lock be takeable, the first id of that order (as before).
    """
    import fcntl
    import tempfile

    ids = list(range(10, 101))
    random.Random(os.getpid()).shuffle(ids)
    for domain in ids:
        path = os.path.join(tempfile.gettempdir(),
                            f'pr-singularity-monitor-ros-domain-{domain}.lock')
        try:
            handle = open(path, 'a')
        except OSError:
            continue
        try:
            fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            handle.close()
            continue
        _DOMAIN_LOCKS.append(handle)              # held until this process exits
        return str(domain)
    return str(ids[0])


# Keep the tests' DDS traffic on this machine and away from any other ROS graph on it. Each
# pytest-xdist worker takes a domain of its own even when it inherited one (from the
# controller, or set by the user): two workers on one domain hear each other's monitors.
if 'ROS_DOMAIN_ID' not in os.environ or 'PYTEST_XDIST_WORKER' in os.environ:
    os.environ['ROS_DOMAIN_ID'] = private_domain_id()
os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')


@pytest.fixture()
def ros_context():
    """Yield a fresh rclpy Context per test, shut down afterwards."""
    import rclpy
    from rclpy.context import Context

    context = Context()
    rclpy.init(context=context)
    try:
        yield context
    finally:
        context.try_shutdown()


@pytest.fixture()
def ros_context_factory():
    """Make Contexts initialised with given command-line args (e.g. --params-file)."""
    import rclpy
    from rclpy.context import Context

    made = []

    def make(args: list[str] | None = None) -> Context:
        context = Context()
        rclpy.init(args=args, context=context)
        made.append(context)
        return context

    yield make
    for context in made:
        context.try_shutdown()


@pytest.fixture(scope='session')
def robot() -> Robot:
    return Robot.default()


def random_poses(n: int, seed: int = 0) -> np.ndarray:
    """Draw n poses around the robot's working region (x, z m; theta, psi rad)."""
    rng = np.random.default_rng(seed)
    return np.column_stack([
        rng.uniform(-0.2, 0.25, n),
        rng.uniform(0.6, 0.85, n),
        np.radians(rng.uniform(-30.0, 30.0, n)),
        np.radians(rng.uniform(-30.0, 40.0, n)),
    ])


@pytest.fixture()
def poses() -> np.ndarray:
    return random_poses(200)


@pytest.fixture(autouse=True)
def _private_ros_home(tmp_path, monkeypatch):
    """
    Give every test its own ROS_HOME.

    The monitor's latch state file never leaks between tests (nor into the user's ~/.ros).
    """
    monkeypatch.setenv('ROS_HOME', str(tmp_path / 'ros_home'))


@pytest.fixture()
def driven(ros_context, tmp_path):
    """
    Build real MonitorNodes driven through their callbacks on a fake clock (rosutil).

    Each on the state file tmp_path/state.json unless given another; all destroyed afterwards.
    cls: a DrivenMonitor subclass (e.g. one that speaks the builders' topics).
    """
    from rosutil import DrivenMonitor

    made: list = []

    def build(cls: type = DrivenMonitor, **params):
        # one latch, one owner: a monitor built while another still holds state.json (both
        # alive in one test) gets a file of its own; one built after a destroy() restores
        held = {m.state_file for m in made if not m.destroyed}
        name = next(n for n in ('state.json', *(f'state-{k}.json' for k in range(1, 1000)))
                    if str(tmp_path / n) not in held)
        monitor = cls(ros_context, {'state_file': str(tmp_path / name), **params})
        made.append(monitor)
        return monitor
    yield build
    for monitor in made:
        if not monitor.destroyed:
            monitor.destroy()
