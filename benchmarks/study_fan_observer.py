"""smc-fan's sliding state observer: the paper's gains on every rig, or poles placed from the rig?

The ESO's and the SPO's error poles are placed on the sampled map at the designed observer
bandwidth (``min(0.8 / T, 0.35 w_u)``); smc-fan keeps the paper's sliding state observer
(``L1 = 63 1/s``, ``L2 = 1205 1/s^2``, ``eps = 2 mm``) on every rig. This study runs smc-fan on
each zoo rig (``tests/zoo``), on both plants at the scenario's period, with the paper's observer
and with its two error poles placed at the designed bandwidth on the sampled map
(:func:`~stewart_pin.control.design.place_poles`, the nominal pole ``a`` averaged over the legs;
the paper's split of each gain between its switching and linear parts and its ``eps`` kept), the
network's learning rate designed for the same 0.05 s adaptation on each (it depends on ``L1``,
``L2``). Per run: the RMS leg error (``rms_error_m``) as a share of the RMS leg motion, as the zoo's table gives it, or why the run did not
complete. The rest of smc-fan's gains are designed as ``compare`` designs them. ``--quick``: the reference rig's linear plant, 2 s runs.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
from stewart_pin.analysis import load_scenario
from stewart_pin.analysis.compare import compare
from stewart_pin.analysis.runs import build
from stewart_pin.control.design import place_poles, poles_at_bandwidth
from stewart_pin.control.errors import GainError
from stewart_pin.control.gains import ObserverGains
from stewart_pin.control.model import state_form
from stewart_pin.control.synthesis import DesignSpec, observer_bandwidth

ZOO = Path(__file__).resolve().parents[1] / "tests" / "zoo"
RIGS = ("bench", "reference", "shaker", "cockpit")


def placed_observer(setup) -> ObserverGains:  # noqa: ANN001
    """The sliding state observer with both error poles at the designed bandwidth on the sampled map."""
    s, paper = setup.scenario, ObserverGains.paper()
    a = float(np.mean(state_form(setup.nominal).a))
    w = observer_bandwidth(s.dt, setup.limits, DesignSpec())
    L1, L2 = place_poles("sso", a, s.dt, poles_at_bandwidth("sso", w, s.dt))
    a1, a2 = L1 * paper.a1 / paper.L1, L2 * paper.a2 / paper.L2
    return ObserverGains(k1=(L1 - a1) * paper.eps, k2=(L2 - a2) * paper.eps, a1=a1, a2=a2, eps=paper.eps)


def share(c, transient: float) -> float:  # noqa: ANN001
    """smc-fan's ``rms_error_m`` over the RMS leg motion after the transient (the zoo's figure)."""
    ref = c.results["smc-fan"].l_ref[c.results["smc-fan"].t >= transient]
    return float(c.metrics["smc-fan"]["rms_error_m"] / np.sqrt(np.mean((ref - ref.mean(axis=0)) ** 2)))


def main(argv: list[str] | None = None) -> dict[str, float]:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="the reference's linear plant, 2 s runs")
    args = ap.parse_args(argv)
    cases = [("reference", "linear")] if args.quick else [(r, p) for r in RIGS for p in ("linear", "hydraulic")]
    out: dict[str, float] = {}
    print("| rig | plant | paper's observer | placed at the designed bandwidth |")
    print("|---|---|---|---|")
    for rig, plant in cases:
        s = load_scenario(ZOO / f"{rig}.toml").replace(plant=plant)
        if args.quick:
            s = s.replace(duration=2.0, transient=0.5)
        setup = build(s)
        cells = []
        for key, make in (("paper", lambda: {}), ("placed", lambda: {"observer": placed_observer(setup)})):
            at = f"{rig}/{plant}/{key}"
            try:
                opts = make()
            except GainError:  # a gain came out negative
                out.update({f"{at}/placeable": 0.0, f"{at}/completed": 0.0, f"{at}/share": float("nan")})
                cells.append("not placeable")
                continue
            c = compare(s, ["smc-fan"], options={"smc-fan": opts}, workers=1, setup=setup)  # as `compare` designs it
            done = c.metrics["smc-fan"].get("status", "completed") == "completed"
            out.update({f"{at}/placeable": 1.0, f"{at}/completed": float(done)})
            out[f"{at}/share"] = share(c, s.transient) if done else float("nan")
            cells.append(f"{100 * out[f'{at}/share']:.3g} %" if done else "stopped")
        print(f"| {rig} | {plant} | " + " | ".join(cells) + " |", flush=True)
    return out


if __name__ == "__main__":
    main()
