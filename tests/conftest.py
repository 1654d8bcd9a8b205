"""Shared fixtures: one loaded reference platform per session, seeded generators."""

from __future__ import annotations

import numpy as np
import pytest

import stewart_pin as sp
from stewart_pin.model.validation import sample_states


@pytest.fixture(scope="session")
def platform() -> sp.StewartPlatform:
    return sp.StewartPlatform.from_urdf()


@pytest.fixture(scope="session")
def platform_no_gravity() -> sp.StewartPlatform:
    return sp.StewartPlatform.from_urdf(gravity=0.0)


@pytest.fixture()
def rng() -> np.random.Generator:
    return np.random.default_rng(12345)


@pytest.fixture(scope="session")
def workspace_states(platform: sp.StewartPlatform) -> tuple[np.ndarray, np.ndarray]:
    """200 random workspace poses with random velocities (seeded)."""
    return sample_states(platform, np.random.default_rng(2024), 200)
