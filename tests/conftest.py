"""Shared fixtures: one loaded reference platform per session, seeded generators."""

from __future__ import annotations

import os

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


def ci_is_set() -> bool:
    """Whether ``CI`` is set to anything truthy (``1``, ``true``, ``yes``, a CI system's own value)."""
    return os.environ.get("CI", "").strip().lower() not in ("", "0", "false", "no", "off")


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_makereport(item, call):  # noqa: ANN001, ANN201
    """Under CI a skip is a failure: browser, Dask and optional-dependency tests must run there."""
    outcome = yield
    report = outcome.get_result()
    if report.skipped and ci_is_set() and not hasattr(report, "wasxfail"):
        report.outcome = "failed"
        reason = report.longrepr[2] if isinstance(report.longrepr, tuple) else str(report.longrepr)
        report.longrepr = f"skipped under CI (CI={os.environ.get('CI')!r}), which counts as a failure: {reason}"
