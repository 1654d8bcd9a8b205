"""The gains each controller is given on a scenario's rig, where each comes from, and its sampled-data checks.

``stewart-pin design`` prints it; ``compare`` warns, before any run, of a controller whose
sampled loop (:mod:`stewart_pin.control.loop_check`) is unstable or near its margin on the
nominal leg, in the rig's rigid-body modes or with the payload and ``K_sv`` off, and of one
whose loop grows on the plant linearised at rest (:mod:`.plant_check`, the hydraulic plant).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from stewart_pin.control import ControllerRegistry
from stewart_pin.control.fuzzy import DEFAULT_ADAPTATION_TIME
from stewart_pin.control.gains import ObserverGains, SlidingGains
from stewart_pin.control.loop_check import LoopCheck, LoopMargins, check_loop
from stewart_pin.control.synthesis import DesignSpec

from stewart_pin.simulation.plants import Plant

from .plant_check import (
    LOWER_STEP,
    LOWER_STEPS,
    PlantLoopCheck,
    linearised_plant,
    lowered_until_it_decays,
    plant_loop_check,
)
from .runs import Setup, check_controller_tables, nominal_plant

__all__ = [
    "controller_gains",
    "gain_origins",
    "designed_options",
    "designed_controller",
    "loop_checks",
    "plant_loop_checks",
    "designer_plant",
    "design_text",
]


def controller_gains(ctrl: Any) -> dict[str, str]:
    """The gains a built controller runs with, as ``name -> value`` text (the built-ins' attributes)."""
    out: dict[str, str] = {}
    sg = getattr(ctrl, "sliding", None)
    if sg is not None:
        out["sliding"] = f"c = {sg.c:.4g} 1/s, K = {sg.K:.4g} m/s^2, Phi = {sg.Phi:.4g} m/s"
    obs = getattr(ctrl, "obs_gains", None)
    if obs is not None:
        out["observer"] = f"L1 = {obs.L1:.4g} 1/s, L2 = {obs.L2:.4g} 1/s^2, eps = {obs.eps:.4g} m"
    est = getattr(ctrl, "estimator", None)
    if est is not None:
        cfg = est.network.config
        rate = f"gamma = {cfg.gamma}" if cfg.gamma is not None else f"adaptation time {cfg.time_constant:.4g} s"
        centre, half, velocity = est.network.input_scales
        out["fan"] = f"{rate}; inputs {centre:.4g} +- {half:.4g} m, +- {velocity:.4g} m/s"
    o = getattr(ctrl, "observer", None)
    g = getattr(o, "gains", None)
    if g is not None and hasattr(g, "bandwidth"):
        out["observer"] = f"bandwidth = {g.bandwidth:.4g} rad/s"
    elif g is not None and hasattr(g, "lam"):
        out["observer"] = f"lambda = {g.lam:.4g} 1/s ({'sampled poles' if g.sampled else 'continuous design'})"
    pid = getattr(ctrl, "gains", None)
    if pid is not None and hasattr(pid, "derivative_filter"):
        out["gains"] = f"omega = {pid.omega:.4g} rad/s, derivative filter {pid.derivative_filter:.4g} s"
    if hasattr(ctrl, "kp") and hasattr(ctrl, "kd"):
        out["omega"] = f"{ctrl.kd / 2:.4g} rad/s"
    return out


def gain_origins(setup: Setup, spec: DesignSpec = DesignSpec()) -> list[str]:
    """The design rules, with this rig's numbers (``docs/physics.md``, "Gains designed from the rig")."""
    dt, lim = setup.scenario.dt, setup.limits
    a_legs, b_legs = setup.nominal.acceleration_form()
    a, b = float(np.mean(a_legs)), float(np.mean(b_legs))
    wu = (
        "none (the nominal model is the plant's)" if lim.unmodelled_mode is None else f"{lim.unmodelled_mode:.4g} rad/s"
    )
    modes = ", ".join(f"{m:.3g}" for m in lim.modal_mass_factors)
    sso = ObserverGains.paper()  # smc-fan's default observer (SMCWithFAN's)
    out = [
        f"nominal leg: a = {a:.4g} 1/s, b = {b:.4g} m/(s^2 V) ({setup.nominal.source})"
        + ("" if lim.unmodelled_mode is None else "; a at most w_u, the velocity gain b / a as found"),
        f"c   = {spec.surface_per_sample} / T = {spec.surface_per_sample / dt:.4g} 1/s   (T = {dt:g} s)",
        f"K   = {spec.reaching_share} b u_max = {spec.reaching_share * b * lim.u_max:.4g} m/s^2"
        f"   (b = {b:.4g} m/(s^2 V), u_max = {lim.u_max:g} V)",
        f"Phi = K T / r, r the largest of {spec.reaching_ratio:g}, 0.8 x, ... with the sampled loop's spectral"
        f" radius <= {spec.radius_target} in each rigid-body mode (M_TL x {modes})",
        f"observer bandwidth = min({spec.observer_per_sample} / T, {spec.observer_per_mode} w_u), the ESO's lowered"
        f" by 0.8 x until its sampled loop's spectral radius <= {spec.radius_target} in each rigid-body mode;"
        f" slowest unmodelled mode w_u: {wu}",
        f"pid omega = min({spec.pid_per_sample} / T, {spec.loop_per_mode} w_u); ctc omega ="
        f" min({spec.surface_per_sample} / T, {spec.loop_per_mode} w_u)",
        f"smc-fan's sliding state observer: the paper's on every rig (L1 = {sso.L1:.4g} 1/s, L2 = {sso.L2:.4g} 1/s^2,"
        f" eps = {sso.eps:g} m), not designed; its network's learning rate designed per leg for a"
        f" {DEFAULT_ADAPTATION_TIME:g} s adaptation",
    ]
    if lim.unmodelled_mode is not None:
        out.append(
            f"on the plant linearised at rest: a designed sliding loop that grows there gets c and K / Phi lowered"
            f" x{LOWER_STEP:g} at a time until it decays (at most {LOWER_STEPS} times)"
        )
    return out


def designer_plant(setup: Setup) -> Plant:
    """The plant as the designer knows it, which the design and the check on the plant are made on.

    The scenario's plant on the nominal machine (the nominal payload, no valve or friction error,
    no disturbance), not the run's true plant, whose errors a Monte-Carlo study draws.
    """
    s = setup.scenario
    platform = setup.platform if s.nominal_payload == s.true_payload else setup.rig.platform(s.nominal_payload)
    return nominal_plant(s, platform)


def designed_options(
    setup: Setup,
    names: Sequence[str],
    reg: ControllerRegistry,
    options: dict[str, dict[str, Any]] | None = None,
    on_plant: bool = True,
) -> dict[str, dict[str, Any]]:
    """Each controller's options as it will run: the scenario's table, ``options``, and its designed sliding gains.

    ``on_plant``: on a plant whose nominal model leaves a mode out (the hydraulic plant), designed
    sliding gains whose loop grows on the plant linearised at rest are lowered until it decays
    (:func:`~.plant_check.lowered_until_it_decays`); ``False``: the nominal leg's design alone.

    Building a sliding controller designs its reaching ratio on the rig's modes
    (:func:`~stewart_pin.control.synthesis.reaching_gains`), which takes a moment; done once
    here, the gains are passed on to every run (and to the check), which then build the
    controller as it was designed. Model-based controllers get their options unchanged.
    """
    s = setup.scenario
    check_controller_tables(s, reg)
    lin = linearised_plant(designer_plant(setup)) if on_plant else None
    published = SlidingGains.tuned()  # what the presets and the printed SMC run: never lowered
    out: dict[str, dict[str, Any]] = {}
    for name in names:
        spec = reg.spec(name)
        given = dict((options or {}).get(name, {}))
        if spec.needs_model:
            out[name] = given
            continue
        opts = {**spec.options_from_data(s.controller.get(name, {})), **given}
        ctrl = reg.create(name, setup.nominal, s.dt, limits=setup.limits, **opts)
        if "sliding" in spec.options and "sliding" not in opts and getattr(ctrl, "sliding", None) is not None:
            given["sliding"] = ctrl.sliding
            if lin is not None and ctrl.sliding != published:  # designed for the rig by the controller

                def build(g: SlidingGains, name: str = name, opts: dict[str, Any] = opts) -> Any:
                    return reg.create(name, setup.nominal, s.dt, limits=setup.limits, **{**opts, "sliding": g})

                given["sliding"], _ = lowered_until_it_decays(build, ctrl.sliding, lin, s.dt, setup.limits.stroke_half)
        out[name] = given
    return out


def loop_checks(
    setup: Setup,
    names: Sequence[str],
    reg: ControllerRegistry,
    margins: LoopMargins | None = None,
    options: dict[str, dict[str, Any]] | None = None,
    modes: bool = True,
) -> list[LoopCheck]:
    """The sampled-data check of each named controller as the scenario builds it (its table's gains and ``options``).

    ``options`` as from :func:`designed_options` (default: designed here); ``modes``: also the
    rig's rigid-body modes (reported, not warned; ``compare`` leaves them out). Model-based controllers
    (``needs_model``) act on the exact model, not the nominal leg, and are left out.
    """
    s = setup.scenario
    out = []
    for name, spec, opts in _as_built(setup, names, reg, options):
        gains = controller_gains(reg.create(name, setup.nominal, s.dt, limits=setup.limits, **opts))
        out.append(check_loop(name, spec.factory, setup.nominal, s.dt, setup.limits, margins, gains, modes, opts))
    return out


def _as_built(
    setup: Setup, names: Sequence[str], reg: ControllerRegistry, options: dict[str, dict[str, Any]] | None
) -> list[tuple[str, Any, dict[str, Any]]]:
    """``(name, spec, options)`` of each named controller the checks judge, its options as the scenario builds it.

    The scenario's table for it, then ``options`` (default: :func:`designed_options`); model-based
    controllers (``needs_model``) are left out.
    """
    options = options if options is not None else designed_options(setup, names, reg)
    table = setup.scenario.controller
    out = []
    for name in names:
        spec = reg.spec(name)
        if not spec.needs_model:
            out.append((name, spec, {**spec.options_from_data(table.get(name, {})), **options.get(name, {})}))
    return out


def plant_loop_checks(
    setup: Setup,
    names: Sequence[str],
    reg: ControllerRegistry,
    options: dict[str, dict[str, Any]] | None = None,
) -> list[PlantLoopCheck]:
    """Each named controller's loop on the plant linearised at rest (:mod:`.plant_check`), as the scenario builds it.

    Empty for a plant whose nominal model is its own (the linear plant); model-based
    controllers (``needs_model``) are left out, as from :func:`loop_checks`.
    """
    lin = linearised_plant(designer_plant(setup))
    if lin is None:
        return []
    s = setup.scenario
    out = []
    for name, _, opts in _as_built(setup, names, reg, options):
        ctrl = reg.create(name, setup.nominal, s.dt, limits=setup.limits, **opts)
        gains = controller_gains(ctrl)
        ctrl = reg.create(name, setup.nominal, s.dt, limits=setup.limits, **opts)  # a fresh one for the loop
        out.append(plant_loop_check(name, ctrl, lin, s.dt, setup.limits.stroke_half, gains))
    return out


def designed_controller(
    setup: Setup, name: str, reg: ControllerRegistry, options: dict[str, dict[str, Any]] | None = None
) -> Any:
    """Controller ``name`` as the rig's design builds it: the scenario's options over the defaults derived from ``setup``.

    ``options``: as from :func:`designed_options` (the gains a run gets, lowered on the plant where
    it asks); default: the nominal leg's design alone.
    """
    spec = reg.spec(name)
    opts = {**spec.options_from_data(setup.scenario.controller.get(name, {})), **(options or {}).get(name, {})}
    if spec.needs_model:
        opts.update(platform=setup.platform, actuator=setup.actuator)
    return reg.create(name, setup.nominal, setup.scenario.dt, limits=setup.limits, **opts)


def _modal_note(radius: float) -> str:
    """What the printout adds when a sliding controller's modes miss the boundary layer's target."""
    target = DesignSpec().radius_target
    if radius <= target:
        return ""
    return (
        f"  (above the {target:g} the boundary layer is designed for: no layer lowers it, the slowest mode is"
        " the controller's own; reported, not warned: see LoopCheck.modal_radius)"
    )


def design_text(setup: Setup, names: Sequence[str], reg: ControllerRegistry) -> tuple[str, list[dict[str, Any]]]:
    """The printout of ``stewart-pin design`` and its JSON-ready data."""
    lines = [f"gains designed for rig {setup.rig.name!r}, plant {setup.scenario.plant}, T = {setup.scenario.dt:g} s:"]
    lines += ["  " + r for r in gain_origins(setup)]
    options = designed_options(setup, names, reg)
    checks = {c.controller: c for c in loop_checks(setup, names, reg, options=options)}
    on_plant = {c.controller: c for c in plant_loop_checks(setup, names, reg, options=options)}
    data = []
    for name in names:
        gains = controller_gains(designed_controller(setup, name, reg, options))
        lines.append(f"{name}:")
        lines += [f"  {k:<9} {v}" for k, v in gains.items()]
        nominal = getattr(designed_controller(setup, name, reg), "sliding", None)
        ran = options.get(name, {}).get("sliding")
        if nominal is not None and ran is not None and ran != nominal:
            lines.append(
                f"            c and K / Phi lowered x{ran.c / nominal.c:.3g} from the nominal leg's design"
                f" (c = {nominal.c:.4g} 1/s, K / Phi = {nominal.K / nominal.Phi:.4g} 1/s): its loop grew on the plant at rest"
            )
        c = checks.get(name)
        if c is None:
            lines.append("  sampled loop: not checked (acts on the exact model, not the nominal leg)")
        else:
            lines.append(
                f"  sampled loop: spectral radius {c.radius:.3f} on the nominal leg, worst {c.worst_radius:.3f}"
                f" (M_TL x{c.worst_case[0]:.3g}, K_sv x{c.worst_case[1]:.3g})"
                + ("" if c.warning is None else "  <- WARNING")
            )
            lines.append(
                f"  in the rig's rigid-body modes: at most {c.modal_radius:.3f} (M_TL x{c.modal_case:.3g})"
                + (_modal_note(c.modal_radius) if "sliding" in reg.spec(name).options else "")
            )
        p = on_plant.get(name)
        if p is not None:
            lines.append(
                f"  on the plant linearised at rest: spectral radius {p.radius:.3f}"
                + ("  <- WARNING: grows" if p.grows else "")
            )
        data.append(
            {
                "controller": name, "gains": gains, "loop": None if c is None else c.to_dict(),
                "plant_loop": None if p is None else p.to_dict(),
            }
        )  # fmt: skip
    return "\n".join(lines), data
