"""The paper's own numbers on the reference rig, measured: what docs/results.md says of them.

Usage: python benchmarks/study_paper_numbers.py [--quick]

Returns (and prints) the figures the "Where it agrees" and "Where it does not" parts of
``docs/results.md`` quote beyond the anchored tables, each measured here:

- ``eps/NAME/...``: the paper's observer boundary layer ``eps = 0.002`` used as the control
  boundary layer (``Phi = 0.002 m/s`` with ``c = 20``, ``K = 40``: ``K T / Phi = 200``), paper
  scenario, linear plant, for smc-fan-paper and smc: the command's energy above 10 Hz
  (``hf_fraction``), the RMS leg error (``rms_error_m``, up to where the run stopped), and
  ``stopped_s``, the time a leg left its stroke (the run's length if none did);
- ``modes/mass_factor_min``, ``modes/mass_factor_max``: the rigid body's masses the legs see in
  its coupled modes, as multiples of the nominal leg's (``LegLimits.modal_mass_factors``);
- ``convergence/smc-fan-paper_s``: when smc-fan-paper's estimate settles below 20 % of
  RMS(``Psi_bar``) (``psi_convergence_s``; left out if it never does);
- ``hydraulic/...``: the paper scenario's nominal model identified on the hydraulic plant
  (``M_TL`` [kg], ``C_TL`` [N s/m] and ``a = C_TL / M_TL`` [1/s] as fitted and with the pole
  capped at the slowest oil column, the fit's error over its band and the held-out multisine's,
  as ``build`` identifies it) and CTC's RMS error there;
- ``linear/fit_error``, ``linear/validation_nrmse``: the same identification on the linear plant,
  whose legs are coupled through the rigid body and carry Coulomb friction;
- what the paper's gains are on these nominal legs (``linear/a_per_s``, the linear plant's
  ``C_TL / M_TL``): ``observer/...``, its sliding state observer's continuous error poles inside
  the boundary layer (``s^2 + L1 s + L2``, the paper's, no damping) and the spectral radius of
  its sampled error map on the linear leg; ``fan/...``, the FAN's adaptation time constant with
  the paper's ``gamma`` on each plant's leg and the ``gamma`` a 0.05 s adaptation needs there
  (:func:`~stewart_pin.control.design.fan_learning_rate`); ``spo/...``, the classical SPO's
  (continuous poles at ``-20``) sampled radius on the hydraulic leg and its time constant.

``--quick``: 2 s runs (the boundary-layer runs then need not stop), to prove the script runs.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
from stewart_pin.analysis.metrics import metrics
from stewart_pin.analysis.runs import build, nominal_plant, run
from stewart_pin.analysis.scenario import BUILTIN
from stewart_pin.control import SlidingGains
from stewart_pin.control.design import error_map, fan_learning_rate, spectral_radius
from stewart_pin.control.fuzzy import FANConfig, centre_basis_square
from stewart_pin.control.gains import ObserverGains, SPOGains

from stewart_pin.errors import SimulationError
from stewart_pin.simulation.identification import identify_nominal

sys.path.insert(0, str(Path(__file__).parent))
from _timing import machine  # noqa: E402

#: The paper's printed sliding gains with its observer's ``eps`` as the control boundary layer [1/s, m/s^2, m/s].
EPS_AS_LAYER = SlidingGains(c=20.0, K=40.0, Phi=0.002)


def _run_to_its_end(s, name, setup, options):  # noqa: ANN001, ANN202
    """The run's metrics and the time it stopped (its length when it did not)."""
    try:
        res = run(s, name, setup=setup, options=options)
        stopped = s.duration
    except SimulationError as exc:  # a leg out of its stroke: the run up to there
        res, stopped = exc.partial, exc.time
    return metrics(res, min(s.transient, stopped / 2)), stopped


def _gains_on_the_legs(a_linear: float, a_hydraulic: float, dt: float) -> dict[str, float]:
    """The paper's observer, FAN and SPO gains on the two nominal legs (see the module doc)."""
    g, fan, spo = ObserverGains.paper(), FANConfig.paper(), SPOGains.paper()
    poles = np.roots([1.0, g.L1, g.L2])
    out = {"linear/a_per_s": a_linear, "observer/continuous_pole_real": float(poles[0].real),
           "observer/continuous_pole_imag": float(abs(poles[0].imag)),
           "observer/sampled_radius_linear": spectral_radius(error_map("sso", (g.L1, g.L2), a_linear, dt))}  # fmt: skip
    phi_sq = centre_basis_square(fan)
    for plant, a in (("linear", a_linear), ("hydraulic", a_hydraulic)):
        unit = float(fan_learning_rate(np.array([a]), g.L1, g.L2, fan.w1, fan.w2, phi_sq, 1.0)[0])  # gamma for 1 s
        out[f"fan/tau_paper_{plant}_s"] = unit / fan.gamma  # tau is inversely proportional to gamma
        out[f"fan/gamma_designed_{plant}"] = unit / 0.05
    lam = spo.lam
    radius = spectral_radius(error_map("spo", (3 * lam, 3 * lam**2, lam**3), a_hydraulic, dt))
    out["spo/continuous_radius_hydraulic"] = radius
    out["spo/continuous_time_constant_s"] = -dt / float(np.log(radius))
    return out


def main(argv: list[str] | None = None) -> dict[str, float]:
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true", help="2 s runs, to prove the script runs")
    args = ap.parse_args(argv)
    paper = BUILTIN["paper"]
    if args.quick:
        paper = paper.replace(duration=2.0, transient=0.5)
    out: dict[str, float] = {}
    setup = build(paper)
    for name in ("smc-fan-paper", "smc"):
        m, stopped = _run_to_its_end(paper, name, setup, {"sliding": EPS_AS_LAYER})
        out[f"eps/{name}/hf_fraction"] = float(m["hf_fraction"])
        out[f"eps/{name}/rms_error_m"] = float(m["rms_error_m"])
        out[f"eps/{name}/stopped_s"] = float(stopped)
    factors = setup.limits.modal_mass_factors
    out["modes/mass_factor_min"], out["modes/mass_factor_max"] = float(min(factors)), float(max(factors))
    m = metrics(run(paper, "smc-fan-paper", setup=setup), paper.transient)
    if m["psi_convergence_s"] is not None:  # None: it never settles (a short --quick run)
        out["convergence/smc-fan-paper_s"] = float(m["psi_convergence_s"])
    hyd = paper.replace(plant="hydraulic")
    hsetup = build(hyd)
    fit = identify_nominal(
        nominal_plant(hyd, hsetup.platform), hsetup.rig.actuator.K_sv, N=512, legs=(0,), u_max=hsetup.rig.u_max
    )
    for stem, nom in (("identified", fit.nominal), ("capped", hsetup.nominal)):
        out[f"hydraulic/{stem}/M_TL_kg"] = float(np.mean(nom.M_TL))
        out[f"hydraulic/{stem}/C_TL_Ns_per_m"] = float(np.mean(nom.C_TL))
        out[f"hydraulic/{stem}/a_per_s"] = float(np.mean(nom.C_TL / nom.M_TL))
    out["hydraulic/fit_error"] = float(np.max(fit.fit_error))
    out["hydraulic/validation_nrmse"] = float(np.max(fit.validation_nrmse))
    lin = identify_nominal(
        nominal_plant(paper, setup.platform), setup.rig.actuator.K_sv, N=512, legs=(0,), u_max=setup.rig.u_max
    )
    out["linear/fit_error"] = float(np.max(lin.fit_error))  # the coupled linear plant, its Coulomb friction
    out["linear/validation_nrmse"] = float(np.max(lin.validation_nrmse))
    out["hydraulic/ctc/rms_error_m"] = float(_run_to_its_end(hyd, "ctc", hsetup, None)[0]["rms_error_m"])
    out.update(_gains_on_the_legs(float(np.mean(setup.nominal.C_TL / setup.nominal.M_TL)),
                                  out["hydraulic/capped/a_per_s"], paper.dt))  # fmt: skip
    mach = machine()
    print(f"the paper's numbers on the reference rig ({paper.duration:g} s runs); {mach['cores']} cores, {mach['cpu']}")
    for k, v in out.items():
        print(f"  {k:40s} {v:.4g}")
    return out


if __name__ == "__main__":
    main()
