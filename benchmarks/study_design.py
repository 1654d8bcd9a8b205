"""The designed default gains on the reference rig at 10 ms, both plants: the figures of ``docs/physics.md``'s gain table.

Usage:
    python benchmarks/study_design.py

Builds the paper scenario on each plant (``analysis.runs.build``: the rig's nominal leg, limits
and modes), creates each registered controller with its designed defaults as ``stewart-pin
design`` does, and reads back the gains they run with: the surface slope ``c`` and reaching
gain ``K`` (sliding gains), the boundary layer's ratio ``r = K T / Phi`` of conventional SMC and
of smc-fan, the ESO's bandwidth, the SPO's ``lambda``, pid's triple pole, ctc's bandwidth and
the FAN's adaptation time. Returns them as figures (``PLANT/NAME``) for ``benchmarks/records.py``.
"""

from __future__ import annotations

import argparse
from typing import Any

from stewart_pin.analysis.runs import build, registry
from stewart_pin.analysis.scenario import BUILTIN


def _create(setup: Any, reg: Any, name: str) -> Any:
    """``name`` with its designed defaults on ``setup``, as ``stewart-pin design`` builds it."""
    spec = reg.spec(name)
    opts = spec.options_from_data(setup.scenario.controller.get(name, {}))
    if spec.needs_model:
        opts.update(platform=setup.platform, actuator=setup.actuator)
    return reg.create(name, setup.nominal, setup.scenario.dt, limits=setup.limits, **opts)


def main(argv: list[str] | None = None) -> dict[str, float]:
    argparse.ArgumentParser().parse_args(argv)
    reg = registry()
    out: dict[str, float] = {}
    for plant in ("linear", "hydraulic"):
        s = BUILTIN["paper"].replace(plant=plant)
        setup = build(s)
        T = s.dt
        smc, fan = _create(setup, reg, "smc"), _create(setup, reg, "smc-fan")
        figures = {
            "c": smc.sliding.c,
            "K": smc.sliding.K,
            "r_smc": smc.sliding.K * T / smc.sliding.Phi,
            "r_smc_fan": fan.sliding.K * T / fan.sliding.Phi,
            "eso_bandwidth": _create(setup, reg, "smc-eso").observer.gains.bandwidth,
            "spo_lambda": _create(setup, reg, "smc-spo").observer.gains.lam,
            "pid_omega": _create(setup, reg, "pid").gains.omega,
            "ctc_omega": _create(setup, reg, "ctc").kd / 2,
            "fan_time": fan.estimator.network.config.time_constant,
        }
        print(f"{plant} plant, T = {T:g} s: " + ", ".join(f"{k} {v:.4g}" for k, v in figures.items()))
        out.update({f"{plant}/{k}": float(v) for k, v in figures.items()})
    return out


if __name__ == "__main__":
    main()
