"""The rig zoo on the hydraulic plant at two control periods, with the designed gains and with gains capped by the oil column.

The zoo's hydraulic rows miss some targets of the rig-zoo table (``docs/results.md``): smc-fan
at 1.7-34 % of the leg motion (at most 1 % wanted), not half smc's error on the shaker and the
cockpit. This study
measures what a faster servo period and a cap of the sliding surface and reaching law by the
slowest oil column (``w_u``, :meth:`Plant.unmodelled_mode`) change:

- ``designed``: the package's design at the scenario's period (as ``compare`` runs it: the
  sliding gains lowered where their loop grows on the plant linearised at rest);
- ``nominal`` (2 ms only; at 10 ms it is ``designed``): the nominal leg's design alone;
- ``capped``: ``c = min(0.2 / T, 0.1 w_u)``, ``K / Phi = min(1 / T, 0.3 w_u)``, ``K`` as designed;

each at the scenario's 10 ms and at 2 ms. It prints, per rig and controller, the RMS leg error,
its share of the RMS leg motion, the command's energy above 10 Hz and ``psi_skill``.
``--quick``: the cockpit only, 4 s runs. Nothing here changes a default; it is a measurement.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
from stewart_pin.analysis import load_scenario
from stewart_pin.analysis.compare import compare
from stewart_pin.analysis.design import designed_options
from stewart_pin.analysis.runs import build, registry
from stewart_pin.control.gains import SlidingGains
from stewart_pin.control.model import state_form
from stewart_pin.control.synthesis import reaching_gains

ZOO = Path(__file__).resolve().parents[1] / "tests" / "zoo"
CONTROLLERS = ("smc", "smc-fan", "smc-eso", "pid")


def capped_gains(setup) -> SlidingGains:
    """The designed sliding gains with ``c`` and the reaching bandwidth ``K / Phi`` capped by the slowest oil column."""
    dt, wu = setup.scenario.dt, setup.limits.unmodelled_mode or np.inf
    designed = reaching_gains(None, setup.nominal, state_form(setup.nominal), dt, setup.limits)  # c and K as designed
    K = designed.K
    return SlidingGains(c=min(designed.c, 0.1 * wu), K=K, Phi=max(K * dt, K / (0.3 * wu)))


def rows(rig: str, setup, gains: str) -> list[dict]:
    s, dt = setup.scenario, setup.scenario.dt
    opts = {}
    if gains == "nominal":  # the nominal leg's design alone, before the check on the plant lowers anything
        opts = designed_options(setup, list(CONTROLLERS), registry(), on_plant=False)
    if gains == "capped":
        sg = capped_gains(setup)
        opts = {n: {"sliding": sg} for n in CONTROLLERS if n.startswith("smc")}
    c = compare(s, list(CONTROLLERS), options=opts, workers=1, setup=setup)
    return [{"rig": rig, "dt": dt, "gains": gains, **row} for row in controller_rows(c, CONTROLLERS)]


def controller_rows(c, names) -> list[dict]:  # noqa: ANN001
    """Per controller of a comparison: its status, RMS leg error [mm], that error's share of the RMS
    leg motion after the transient, its command's energy above 10 Hz and ``psi_skill`` (``None``
    where a run gave none)."""
    out = []
    for n in names:
        m, r = c.metrics[n], c.results[n]
        ref = r.l_ref[r.t >= c.scenario.transient]
        motion = float(np.sqrt(np.mean((ref - ref.mean(axis=0)) ** 2)))
        e = m.get("rms_error_m")
        out.append(
            {
                "controller": n, "status": m.get("status", "completed"),
                "rms_mm": None if e is None else 1e3 * e,
                "share": None if e is None else e / motion,
                "hf": m.get("hf_fraction"), "skill": m.get("psi_skill"),
            }
        )  # fmt: skip
    return out


def _f(v, fmt: str) -> str:
    return "-" if v is None else format(v, fmt)


def figures(rows_: list[dict]) -> dict[str, float]:
    """The record's figures: per rig, period, gains and controller, the error's share of the motion and
    the command's energy above 10 Hz (``nan`` where a run gave none), keyed ``rig/T/gains/controller/what``."""
    out: dict[str, float] = {}
    for r in rows_:
        key = f"{r['rig']}/{r['dt']:g}/{r['gains']}/{r['controller']}"
        out[f"{key}/share"] = float("nan") if r["share"] is None else float(r["share"])
        out[f"{key}/hf"] = float("nan") if r["hf"] is None else float(r["hf"])
        out[f"{key}/completed"] = float(r["status"] == "completed")
    return out


def main(argv: list[str] | None = None) -> dict[str, float]:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--quick", action="store_true", help="the cockpit only, 4 s runs")
    args = ap.parse_args(argv)
    rigs = ("cockpit",) if args.quick else ("bench", "reference", "shaker", "cockpit")
    duration = 4.0 if args.quick else 10.0
    print(f"{'rig':<10} {'T [s]':>6} {'gains':<9} {'controller':<8} {'RMS e [mm]':>10} {'of motion':>9} "
          f"{'u > 10 Hz':>9} {'skill':>6}  status")  # fmt: skip
    out = []
    for rig in rigs:
        for dt in (0.01, 0.002):
            setup = build(load_scenario(ZOO / f"{rig}.toml").replace(plant="hydraulic", dt=dt, duration=duration))
            for gains in ("designed", "capped") if dt == 0.01 else ("nominal", "designed", "capped"):
                for r in rows(rig, setup, gains):
                    out.append(r)
                    print(f"{rig:<10} {dt:>6g} {gains:<9} {r['controller']:<8} {_f(r['rms_mm'], '.3f'):>10} "
                          f"{_f(r['share'] and 100 * r['share'], '.2f'):>8}% {_f(r['hf'], '.3f'):>9} "
                          f"{_f(r['skill'], '.2f'):>6}  {r['status']}", flush=True)  # fmt: skip
    return figures(out)


if __name__ == "__main__":
    sys.exit(0 if main() else 1)
