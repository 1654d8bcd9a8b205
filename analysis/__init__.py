"""Scenarios, runs, metrics, figures, comparisons, sweeps, animation export and the ``stewart-pin`` CLI.

Installed and imported as ``stewart_pin.analysis``; it composes the model
(``stewart_pin``) and the controllers (``stewart_pin.control``). Attributes load
lazily, so importing the package is cheap.
"""

from __future__ import annotations

import importlib
from typing import Any

if __name__ != "stewart_pin.analysis":  # pragma: no cover - guard against a wrong install
    raise ImportError(f"this package must be imported as 'stewart_pin.analysis', not {__name__!r}")

_LAZY = {
    "compare": ".compare",
    "Comparison": ".compare",
    "format_table": ".compare",
    "Scenario": ".scenario",
    "load_scenario": ".scenario",
    "scenario_to_toml": ".scenario",
    "BUILTIN": ".scenario",
    "ScenarioError": ".scenario",
    "build": ".runs",
    "run": ".runs",
    "registry": ".runs",
    "metrics": ".metrics",
    "sweep": ".sweep",
    "sweep_runs": ".sweep",
    "monte_carlo_runs": ".sweep",
    "export_html": ".animation",
    "RobotTrajectory": ".animation",
    "LiveViewer": ".animation",
    "ComputedTorqueController": ".ctc",
}

__all__ = sorted(_LAZY)


def __getattr__(name: str) -> Any:
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module 'stewart_pin.analysis' has no attribute {name!r}")
    value = getattr(importlib.import_module(module, __name__), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return __all__
