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


#: The quick tier (``pytest -m quick``): unit and identity tests, no integration runs of seconds;
#: under a minute on two cores. Everything else runs in the full suite only.
QUICK_MODULES = {
    "test_gains", "test_prose", "test_control_parts", "test_geometry", "test_kinematics", "test_state", "test_urdf",
    "test_names", "test_errors", "test_design", "test_control", "test_estimators", "test_nominal",
    "test_dynamics", "test_mjcf", "test_fuzz", "test_cluster", "test_montecarlo", "test_metrics", "test_hydraulic_law", "test_palette", "test_scenario", "test_magnification", "test_sweep_specs",
    "test_controller_batch", "test_identification", "test_linearisation", "test_plant_check", "test_lazy",
}  # fmt: skip


def pytest_collection_modifyitems(config, items):  # noqa: ANN001, ANN201
    """Mark the quick tier's tests (those of :data:`QUICK_MODULES` that are not marked slow or browser)."""
    for item in items:
        name = item.path.stem if hasattr(item, "path") else ""
        if name in QUICK_MODULES and not any(item.get_closest_marker(m) for m in ("slow", "browser")):
            item.add_marker(pytest.mark.quick)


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


#: Per tier, the tests run and their time (setup, call and teardown) summed over the workers [s].
_TIER_TESTS: dict[str, int] = {"quick": 0, "rest": 0}
_TIER_SECONDS: dict[str, float] = {"quick": 0.0, "rest": 0.0}


def pytest_runtest_logreport(report):  # noqa: ANN001, ANN201
    """Add each phase's time to its test's tier, and count the test once (at its call)."""
    tier = "quick" if "quick" in report.keywords else "rest"
    _TIER_SECONDS[tier] += report.duration
    _TIER_TESTS[tier] += report.when == "call"


def pytest_terminal_summary(terminalreporter, exitstatus, config):  # noqa: ANN001, ANN201
    """One line per tier: its tests and their summed time (on n workers the wall time is about 1/n of it)."""
    if not any(_TIER_TESTS.values()):
        return
    for tier, label in (("quick", "quick tier (pytest -m quick)"), ("rest", "the rest of the suite")):
        terminalreporter.write_line(
            f"{label}: {_TIER_TESTS[tier]} tests, {_TIER_SECONDS[tier]:.1f} s of test time summed over the workers"
        )
