"""Shared fixtures: the default robot and reproducible random poses inside the workspace."""

from __future__ import annotations

import numpy as np
import pytest

from pr_singularity_monitor.kinematics import Robot


@pytest.fixture(scope="session")
def robot() -> Robot:
    return Robot.default()


def random_poses(n: int, seed: int = 0) -> np.ndarray:
    """n poses around the robot's working region (x, z m; theta, psi rad)."""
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
