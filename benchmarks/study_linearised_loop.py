"""The sampled-data check on the plant itself: each controller's loop on the hydraulic plant linearised at rest.

The package's check (``stewart-pin design``; :mod:`stewart_pin.control.loop_check`) closes each
controller's loop on the nominal leg of Eq. 22, which has no oil column. This study closes the
same controller objects, with the gains the nominal leg's design gives them (before the design
on the plant lowers any), on the whole hydraulic plant
linearised at rest at home (:func:`stewart_pin.simulation.linearisation.linearise`: six oil
columns, the spools, the coupled rigid body, sampled exactly over each period) and reads the
spectral radius off the response the same way (:func:`stewart_pin.analysis.plant_check.plant_radius`,
the check ``compare`` and ``design`` make; 3 s). Two plants per rig:

- ``at rest``: as linearised, the seals' Coulomb friction with its slope at zero velocity (a
  damping of ``F_c / v_s``, which the legs have only when they stand still);
- ``in motion``: the Coulomb friction left out, as its slope is nil once ``|ld| >> v_s``; the
  viscous friction kept. Neither has the valve's flow-pressure slope of an open spool.

Rigs: the zoo's four (``tests/zoo``), at the scenario's 10 ms and at 2 ms. Prints, per rig and
period, each controller's radius on the nominal leg, at rest and in motion, and the slowest oil
column's frequency and damping. ``--quick``: the cockpit at 10 ms. Nothing here changes a
default; it is a measurement.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from stewart_pin.analysis import load_scenario
from stewart_pin.analysis.compare import registry
from stewart_pin.analysis.design import designed_options, loop_checks
from stewart_pin.analysis.plant_check import plant_radius
from stewart_pin.analysis.runs import build

from stewart_pin.simulation.linearisation import linearise

ZOO = Path(__file__).resolve().parents[1] / "tests" / "zoo"
CONTROLLERS = ("smc", "smc-fan", "smc-eso", "pid")
RIGS = ("bench", "reference", "shaker", "cockpit")
PERIODS = (0.01, 0.002)


def rig_figures(rig: str, dt: float) -> dict[str, float]:
    """The figures of one rig at one period, keyed ``rig/T/plant/controller`` and ``rig/T/plant/w_u|zeta``."""
    out: dict[str, float] = {}
    base = load_scenario(ZOO / f"{rig}.toml").replace(plant="hydraulic", dt=dt)
    reg = registry()
    for label, s in (
        ("at rest", base),
        ("in motion", base.replace(rig=base.rig.replace(**{"actuator.coulomb_friction": 0.0}))),
    ):
        setup = build(s)
        opts = designed_options(setup, CONTROLLERS, reg, on_plant=False)  # what the check judges, not what it lowers
        if label == "at rest":  # the package's own check, on the nominal leg
            for c in loop_checks(setup, CONTROLLERS, reg, options=opts, modes=False):
                out[f"{rig}/{dt}/nominal/{c.controller}"] = c.radius
        lin = linearise(setup.plant)
        w, zeta = lin.modes()
        out[f"{rig}/{dt}/{label}/w_u"], out[f"{rig}/{dt}/{label}/zeta"] = float(w[0]), float(zeta[0])
        for name in CONTROLLERS:
            spec = reg.spec(name)
            o = {**spec.options_from_data(s.controller.get(name, {})), **opts.get(name, {})}
            ctrl = reg.create(name, setup.nominal, dt, limits=setup.limits, **o)
            out[f"{rig}/{dt}/{label}/{name}"] = plant_radius(lin, ctrl, dt, setup.limits.stroke_half)
    return out


def main(argv: list[str] | None = None) -> dict[str, float]:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="the cockpit at 10 ms")
    args = ap.parse_args(argv)
    cases = [("cockpit", 0.01)] if args.quick else [(r, dt) for r in RIGS for dt in PERIODS]
    figures: dict[str, float] = {}
    print("spectral radius on the nominal leg / the plant at rest / the plant in motion (ratio to 1: > 1 grows)")
    for rig, dt in cases:
        f = rig_figures(rig, dt)
        figures.update(f)
        cells = [f"{n} {f[f'{rig}/{dt}/nominal/{n}']:.3f} / {f[f'{rig}/{dt}/at rest/{n}']:.3f} / "
                 f"{f[f'{rig}/{dt}/in motion/{n}']:.3f}" for n in CONTROLLERS]  # fmt: skip
        print(f"{rig} T = {dt:g} s: " + "; ".join(cells))
        print(
            f"  slowest oil column: {f[f'{rig}/{dt}/at rest/w_u']:.4g} rad/s, damping {f[f'{rig}/{dt}/at rest/zeta']:.3f}"
            f" at rest, {f[f'{rig}/{dt}/in motion/zeta']:.3f} in motion"
        )
    return figures


if __name__ == "__main__":
    main()
