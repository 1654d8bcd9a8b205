"""The designed default gains on the reference rig at 10 ms, both plants: the figures of ``docs/physics.md``'s gain table.

Usage:
    python benchmarks/study_design.py

Builds the paper scenario on each plant (``analysis.runs.build``: the rig's nominal leg, limits
and modes), creates each registered controller with its designed defaults as ``stewart-pin
design`` does (``analysis.design.designed_controller``), and reads back the gains they run with:
the surface slope ``c`` and reaching gain ``K`` (sliding gains), the boundary layer's ratio ``r = K T / Phi`` of conventional SMC and
of smc-fan, the ESO's bandwidth, the SPO's ``lambda``, pid's triple pole, ctc's bandwidth and
the FAN's adaptation time. Returns them as figures (``PLANT/NAME``) for ``benchmarks/records.py``.
"""

from __future__ import annotations

import argparse

from stewart_pin.analysis.design import designed_controller
from stewart_pin.analysis.runs import build, registry
from stewart_pin.analysis.scenario import BUILTIN


def main(argv: list[str] | None = None) -> dict[str, float]:
    argparse.ArgumentParser().parse_args(argv)
    reg = registry()
    out: dict[str, float] = {}
    for plant in ("linear", "hydraulic"):
        s = BUILTIN["paper"].replace(plant=plant)
        setup = build(s)
        T = s.dt
        smc, fan = designed_controller(setup, "smc", reg), designed_controller(setup, "smc-fan", reg)
        figures = {
            "c": smc.sliding.c,
            "K": smc.sliding.K,
            "r_smc": smc.sliding.K * T / smc.sliding.Phi,
            "r_smc_fan": fan.sliding.K * T / fan.sliding.Phi,
            "eso_bandwidth": designed_controller(setup, "smc-eso", reg).observer.gains.bandwidth,
            "spo_lambda": designed_controller(setup, "smc-spo", reg).observer.gains.lam,
            "pid_omega": designed_controller(setup, "pid", reg).gains.omega,
            "ctc_omega": designed_controller(setup, "ctc", reg).kd / 2,
            "fan_time": fan.estimator.network.config.time_constant,
        }
        print(f"{plant} plant, T = {T:g} s: " + ", ".join(f"{k} {v:.4g}" for k, v in figures.items()))
        out.update({f"{plant}/{k}": float(v) for k, v in figures.items()})
    return out


if __name__ == "__main__":
    main()
