"""Scenarios, runs, metrics, figures, comparisons, sweeps, animation export and the ``stewart-pin`` CLI.

Installed and imported as ``stewart_pin.analysis``; it composes the model
(``stewart_pin``) and the controllers (``stewart_pin.control``).
"""

from __future__ import annotations

if __name__ != "stewart_pin.analysis":  # pragma: no cover - guard against a wrong install
    raise ImportError(f"this package must be imported as 'stewart_pin.analysis', not {__name__!r}")

# Functions named like their modules (compare, sweep, metrics) are bound here eagerly, so that
# ``from stewart_pin.analysis import compare`` is always the function, never the module.
from .animation import LiveViewer, RobotTrajectory, export_html  # noqa: E402
from .compare import Comparison, compare, format_table  # noqa: E402
from .ctc import ComputedTorqueController  # noqa: E402
from .metrics import Metric, MetricRegistry, default_metrics, metrics  # noqa: E402
from .runs import build, registry, run  # noqa: E402
from .scenario import BUILTIN, Scenario, ScenarioError, load_scenario, scenario_to_toml  # noqa: E402
from .sweep import monte_carlo_runs, sweep, sweep_runs  # noqa: E402

__all__ = [
    "BUILTIN",
    "Comparison",
    "ComputedTorqueController",
    "LiveViewer",
    "Metric",
    "MetricRegistry",
    "RobotTrajectory",
    "Scenario",
    "ScenarioError",
    "build",
    "compare",
    "default_metrics",
    "export_html",
    "format_table",
    "load_scenario",
    "metrics",
    "monte_carlo_runs",
    "registry",
    "run",
    "scenario_to_toml",
    "sweep",
    "sweep_runs",
]
