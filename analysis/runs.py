"""From a :class:`~stewart_pin.analysis.scenario.Scenario` to a simulation run.

``build(scenario)`` makes the true platform (with the scenario's payload), the
plant, the controllers' nominal model (for the nominal payload) and the pose
reference; ``run(scenario, name)`` simulates one controller on it, ``run_together(scenario,
names)`` several in one batch (each run equal to its own ``run`` bit for bit).
"""

from __future__ import annotations

import functools
import math
import pickle
from collections.abc import Callable
from dataclasses import dataclass, fields
from typing import Any

import numpy as np
from stewart_pin.control import ControllerRegistry, default_registry
from stewart_pin.control.model import LegLimits
from stewart_pin.control.synthesis import DesignSpec, surface_slope

from stewart_pin import HydraulicActuator, NominalModel, StewartPlatform
from stewart_pin.errors import InputError, SimulationError
from stewart_pin.lazy import lazy_module
from stewart_pin.model.arm import MountedArm
from stewart_pin.rig import BUILTIN_RIGS, Rig, RigSummary
from stewart_pin.simulation import Sensor, simulate
from stewart_pin.simulation.batch import BatchRun, simulate_batch
from stewart_pin.simulation.identification import identify_nominal
from stewart_pin.simulation.plants import ArmPlant, Disturbance, Plant, RigErrors, SwitchedPlant, default_plants
from stewart_pin.simulation.results import SimulationResult
from stewart_pin.simulation.trajectory import (
    AXES,
    JointMotion,
    PoseReference,
    SampledReference,
    SumOfSines,
    pose_samples,
)

from .arm import ArmSpec, build_arm
from .ctc import make_ctc
from .scenario import RAMP_STEPS, Event, Scenario, ScenarioError, recorded_surge_acceleration

signal = lazy_module("scipy.signal")  # imported at its first use (stewart_pin.lazy)

__all__ = [
    "Setup",
    "build",
    "identified_key",
    "run",
    "run_together",
    "make_controller",
    "finish_run",
    "registry",
    "check_reachable",
    "pose_reference",
    "leg_limits",
    "check_controller_tables",
    "gravity_share",
]


def registry() -> ControllerRegistry:
    """The control layer's built-ins plus ``ctc`` (which needs the exact model)."""
    r = default_registry.copy()
    r.register(
        "ctc",
        make_ctc,
        "computed torque on the exact Pinocchio model (best case)",
        colour="#7f7f7f",
        needs_model=True,
        default_rank=4,
        options={"omega": float},
    )
    return r


@dataclass(frozen=True, eq=False)
class Setup:
    """Everything a run of a scenario needs.

    Attributes:
        scenario: The scenario.
        platform: The true platform (the scenario's payload).
        actuator: The true actuator of Eq. 20 (``K_sv`` off by the scenario's error).
        plant: The true plant.
        nominal: The controllers' nominal model.
        reference: The pose reference.
        rig: The machine (every limit comes from it).
        limits: The rig's limits as the controllers get them.
        warnings: Sizing warnings for this scenario (legs faster than the valve allows, ...).
        arm: The arm the platform carries and its joint motion (a scenario's ``[arm]``), or ``None``.
    """

    scenario: Scenario
    platform: StewartPlatform
    actuator: HydraulicActuator
    plant: Plant
    nominal: NominalModel
    reference: PoseReference
    rig: Rig
    limits: LegLimits
    warnings: tuple[str, ...] = ()
    arm: tuple[MountedArm, JointMotion] | None = None

    def __repr__(self) -> str:
        """One line: the scenario, the plant, the nominal model's source and the warnings' count."""
        source = getattr(self.nominal, "source", None) or "nominal"
        return (
            f"Setup(scenario {self.scenario.name!r} on rig {self.rig.name!r}: {type(self.plant).__name__}, "
            f"{source} nominal model, {len(self.warnings)} sizing warning(s))"
        )


def check_controller_tables(s: Scenario, reg: ControllerRegistry) -> None:
    """Refuse a scenario's ``[controller.NAME]`` table for an unknown controller or with options it refuses."""
    for name, table in s.controller.items():
        if name not in reg:
            raise ScenarioError(f"controller.{name}", f"no such controller; known: {', '.join(reg.names())}")
        reg.spec(name).options_from_data(table)


def leg_limits(
    rig: Rig, platform: StewartPlatform, nominal: NominalModel | None = None, plant: Plant | None = None
) -> LegLimits:
    """What the controllers get of the rig: its valve limit, the mean mid-stroke and half stroke [m].

    With the ``nominal`` model, also the rigid body's modal masses over it (the eigenvalues of the
    cylinder-space inertia of Eq. 21 with the oil mass, at home, over the mean nominal ``M_TL``);
    with the ``plant``, the slowest mode the nominal model leaves out (:meth:`Plant.unmodelled_mode`).
    """
    stroke = platform.stroke_limits
    factors: tuple[float, ...] = (1.0,)
    if nominal is not None:
        M = platform.cylinder_space_dynamics(platform.home_pose, np.zeros(6)).M + np.diag(
            np.broadcast_to(rig.actuator.M_A, (6,))
        )
        mu = np.linalg.eigvalsh(0.5 * (M + M.T)) / float(np.mean(nominal.M_TL))
        factors = tuple(float(f) for f in np.unique(np.round(mu, 6)))
    return LegLimits(
        u_max=rig.u_max,
        stroke_centre=float(stroke.mean()),
        stroke_half=float((stroke[:, 1] - stroke[:, 0]).mean() / 2),
        modal_mass_factors=factors,
        unmodelled_mode=None if plant is None else plant.unmodelled_mode(),
    )


def pose_reference(s: Scenario, home: np.ndarray, gravity: float) -> PoseReference:
    """The scenario's pose reference about ``home``."""
    if s.washout is None:
        return SumOfSines(tuple(home), dict(s.motion.axes), s.motion.ramp_time)

    w = s.washout
    t = np.arange(0.0, s.duration + 0.5, 0.005)
    acc = w.scale * recorded_surge_acceleration(t)
    wn = 2 * math.pi * w.frequency
    # position = HP(acc) integrated twice = acc / (s^2 + 2 zeta wn s + wn^2)
    _, x, _ = signal.lsim(([1.0], [1.0, 2 * w.damping * wn, wn * wn]), acc, t)
    wt = 2 * math.pi * w.tilt_frequency
    _, tilt, _ = signal.lsim(([wt], [1.0, wt]), acc / gravity, t)
    q = np.tile(home, (len(t), 1))
    q[:, 0] += x
    q[:, 4] += tilt  # nose-up pitch under forward acceleration
    for axis, sines in s.motion.axes.items():
        i = AXES.index(axis)
        for sn in sines:
            q[:, i] += sn.amplitude * np.sin(2 * math.pi * sn.frequency * t + sn.phase)
    return SampledReference(t, q)


def check_reachable(s: Scenario, platform: StewartPlatform, reference: PoseReference) -> None:
    """Raise :class:`ScenarioError` if the reference leaves the workspace.

    Checked at 40 samples per period of the fastest sine (a peak is then missed by at most
    0.3 %), at least every control period and every 10 ms.
    """
    f_max = max((sn.frequency for sines in s.motion.axes.values() for sn in sines), default=0.0)
    step = min(0.01, s.dt, 1.0 / (40.0 * f_max) if f_max > 0 else 0.01)
    t = np.arange(0.0, s.duration + 1e-9, step)
    q = pose_samples(reference, t)[0]
    ok = platform.kinematics.workspace_mask(q)
    if not np.all(ok):
        k = int(np.argmin(ok))
        try:
            platform.check_pose(q[k])
        except Exception as exc:  # the precise reason: stroke, joint limit or singularity
            raise ScenarioError("motion", f"leaves the workspace at t = {t[k]:.2f} s: {exc}") from exc
        raise ScenarioError("motion", f"leaves the workspace at t = {t[k]:.2f} s")


def _disturbance(s: Scenario) -> Disturbance | None:
    """The scenario's sine wrench on one pose axis as a function of time, or ``None``."""
    if s.disturbance is None:
        return None
    d = s.disturbance
    i = AXES.index(d.axis)

    def wrench(t: float) -> np.ndarray:
        w = np.zeros(6)
        w[i] = d.offset + d.amplitude * math.sin(2 * math.pi * d.frequency * t)
        return w

    return wrench


def _plant(s: Scenario, platform: StewartPlatform, errors: RigErrors, disturbance: Disturbance | None) -> Plant:
    """The scenario's plant, built by its registered class from the rig (the linear plant with the arm, with ``[arm]``)."""
    if s.arm is not None:
        arm, motion = _arm(s.arm, platform.gravity)
        actuator = s.rig.actuator.with_errors(errors.ksv_error, errors.friction_scale)
        return ArmPlant(platform, actuator, arm, motion, disturbance)
    return default_plants.get(s.plant).from_rig(s.rig, platform, errors, disturbance)


@functools.lru_cache(maxsize=8)
def _arm(spec: ArmSpec, gravity: float) -> tuple[MountedArm, JointMotion]:
    """The scenario's arm, loaded once per spec (the plants of a switched run share it)."""
    return build_arm(spec, gravity)


def nominal_plant(s: Scenario, platform: StewartPlatform) -> Plant:
    """The scenario's plant on the nominal machine (no valve or friction error, no disturbance): what is identified."""
    return _plant(s, platform, RigErrors(), None)


def identified_key(s: Scenario) -> tuple[Any, ...] | None:
    """What a scenario's identified nominal model depends on (its key in :func:`build`'s ``nominals``).

    The plant, the rig, the nominal payload and the arm: runs that differ only in their true
    machine (payload, valve error, friction, disturbance, motion, controller) share it. ``None``
    when the scenario's nominal model is analytic, not identified.
    """
    mode = s.nominal if s.nominal != "auto" else default_plants.get(s.plant).nominal_by_default
    if mode == "analytic":
        return None
    return (s.plant, s.rig.fingerprint(), s.nominal_payload, s.arm)


def build(s: Scenario, *, nominals: dict[Any, Any] | None = None) -> Setup:
    """Platform, actuator, plant, nominal model and reference of a scenario.

    Args:
        s: The scenario.
        nominals: A cache shared by the builds of a batch, of identified nominal models, the
            nominal machine's platform and the reference: the identification (an open-loop test
            on the nominal machine, the longest part of a hydraulic build) depends only on the
            plant, the rig and the nominal payload, the platform (a URDF written and parsed, most
            of a linear build) only on the rig and the payload, and the reference with its
            workspace check only on the motion, the geometry and gravity, so runs that differ in
            their true payload, valve error or friction share them. Deterministic, so a cached
            model equals the one identified again bit for bit, and a platform or a reference the
            one built again.

    Raises:
        ScenarioError: The motion leaves the workspace.
    """
    rig = s.rig
    errors = RigErrors(ksv_error=s.ksv_error, friction_scale=s.friction_scale)
    actuator = rig.actuator.with_errors(errors.ksv_error, errors.friction_scale)
    platform = rig.platform(s.payload_mass)
    summary = rig.summary(platform=platform)  # sized once: the refusal below and the warnings use it
    plant_class = default_plants.get(s.plant)
    problem = plant_class.static_load_problem(rig, summary)
    if problem is not None:
        raise ScenarioError(*problem)
    # the motion and its check depend on the scenario's motion, the geometry and gravity only: once per batch
    motion = pickle.dumps((s.motion, s.washout, s.duration, s.dt, platform.home_pose.tobytes(), platform.gravity))
    reference_key = ("reference", rig.fingerprint(), motion)
    reference = nominals.get(reference_key) if nominals is not None else None
    if reference is None:
        reference = pose_reference(s, platform.home_pose, platform.gravity)
        check_reachable(s, platform, reference)
        if nominals is not None:
            nominals[reference_key] = reference
    disturbance = _disturbance(s)
    plant = _plant(s, platform, errors, disturbance)
    switches = _switches(s)
    if switches:
        plant = _switched(s, plant, switches, disturbance)
    if s.nominal_payload == s.true_payload:
        nominal_platform = platform
    else:  # the nominal machine's platform: one per rig and payload in a batch
        platform_key = ("platform", rig.fingerprint(), s.nominal_payload)
        cached_platform = nominals.get(platform_key) if nominals is not None else None
        nominal_platform = cached_platform if cached_platform is not None else rig.platform(s.nominal_payload)
        if nominals is not None:
            nominals[platform_key] = nominal_platform
    key = identified_key(s)
    if key is None:
        home = rig.actuator.total_dynamics(
            nominal_platform.cylinder_space_dynamics(nominal_platform.home_pose, np.zeros(6))
        )
        nominal = NominalModel.analytic(home, rig.actuator)  # the designer's actuator: nominal K_sv, nominal friction
    else:  # identified on the nominal machine: no errors, no disturbance
        cached = None if nominals is None else nominals.get(key)
        nominal = (
            cached
            if cached is not None
            else identify_nominal(
                nominal_plant(s, nominal_platform), rig.actuator.K_sv, N=512, legs=(0,), u_max=rig.u_max
            ).nominal
        )
        if nominals is not None:
            nominals[key] = nominal
    warnings = _warnings(s, plant_class, summary, platform, reference)
    # what the designer knows: the nominal payload (its modes, its oil columns)
    designer_plant = plant if nominal_platform is platform else nominal_plant(s, nominal_platform)
    # a leg answers no faster than its slowest oil column (NominalModel.with_pole_at_most)
    nominal = nominal.with_pole_at_most(designer_plant.unmodelled_mode())
    limits = leg_limits(rig, nominal_platform, nominal, designer_plant)
    arm = None if s.arm is None else _arm(s.arm, platform.gravity)
    return Setup(s, platform, actuator, plant, nominal, reference, rig, limits, warnings, arm)


@dataclass(frozen=True, eq=False)
class ScenarioSizing:
    """A scenario's rig sized for its payload, plant and motion, as :func:`build` sizes it (``info --scenario``).

    Attributes:
        platform: The rig's platform at the scenario's payload.
        summary: The rig's sizing at home (:meth:`~stewart_pin.rig.Rig.summary`).
        warnings: What :func:`build` says before a run: the rig's problems on the fields the plant
            uses, the valve speeds the motion needs, the period against the motion and rig fields
            the plant ignores, each one line.
    """

    platform: StewartPlatform
    summary: RigSummary
    warnings: tuple[str, ...]


def scenario_sizing(s: Scenario) -> ScenarioSizing:
    """Size ``s``'s rig for its payload, plant and motion without building a plant or identifying a model.

    Raises:
        ScenarioError: The motion leaves the workspace.
    """
    platform = s.rig.platform(s.payload_mass)
    summary = s.rig.summary(platform=platform)
    reference = pose_reference(s, platform.home_pose, platform.gravity)
    check_reachable(s, platform, reference)
    return ScenarioSizing(platform, summary, _warnings(s, default_plants.get(s.plant), summary, platform, reference))


def _switches(s: Scenario) -> list[tuple[float, dict[str, float]]]:
    """The scenario's ``[payload_step]`` and ``[[event]]`` as ``(time, state)`` switches, in time order.

    The state holds every :data:`~stewart_pin.analysis.scenario.EVENT_FIELDS` entry from that
    moment on; a ramp of ``ramp`` seconds becomes :data:`~stewart_pin.analysis.scenario.RAMP_STEPS`
    steps, step ``j`` (of ``N``) reaching ``j / N`` of the change at ``time + (j - 1/2) ramp / N``
    (where the linear ramp crosses it halfway).
    """
    events = list(s.events)
    if s.payload_step is not None:
        events.append(Event(time=s.payload_step.time, payload_mass=s.payload_step.mass))
    if not events:
        return []
    g = s.rig.geometry
    state: dict[str, float] = {
        "payload_mass": float(s.true_payload) if s.true_payload is not None else 0.0,
        "payload_offset_x": 0.0 if g is None else g.payload_offset_x,
        "payload_offset_y": 0.0 if g is None else g.payload_offset_y,
        "friction_scale": s.friction_scale,
        "ksv_error": s.ksv_error,
    }
    out: list[tuple[float, dict[str, float]]] = []
    for e in sorted(events, key=lambda e: e.time):
        start, target = dict(state), {**state, **e.changes()}
        if e.ramp == 0.0:
            out.append((e.time, target))
        else:
            for j in range(1, RAMP_STEPS + 1):
                frac = j / RAMP_STEPS
                step = {k: start[k] + frac * (target[k] - start[k]) for k in state}
                out.append((e.time + (j - 0.5) * e.ramp / RAMP_STEPS, step))
        state = target
    return out


def _switched(
    s: Scenario, first: Plant, switches: list[tuple[float, dict[str, float]]], disturbance: Disturbance | None
) -> Plant:
    """The plant that switches, at each of ``switches``, to the machine of its state (the controllers are not told)."""
    platforms: dict[tuple[float, float, float], StewartPlatform] = {}
    plants = [first]
    for _, st in switches:
        key = (st["payload_mass"], st["payload_offset_x"], st["payload_offset_y"])
        if key not in platforms:
            geometry = {} if s.rig.has_own_payload else dict(zip(("payload_offset_x", "payload_offset_y"), key[1:]))
            platforms[key] = s.rig.platform(None if s.rig.has_own_payload else key[0], **geometry)
        plants.append(_plant(s, platforms[key], RigErrors(st["ksv_error"], st["friction_scale"]), disturbance))
    return SwitchedPlant(plants, [t for t, _ in switches])


def gravity_share(plant: Plant, res: SimulationResult, transient: float) -> float | None:
    """``psi_gravity_share``: RMS of the static load ``G~(q)`` [N] over RMS of ``Psi`` after the transient.

    ``G~`` is the gravity part of the perturbation of Eq. 22 (Eq. 21's ``G_T`` at the run's
    poses, on the platform in force at each sample); about 1 when gravity is most of what an
    estimator has to learn (a constant per leg then does well), small when the dynamics are.
    ``None`` without a recorded ``Psi`` or samples after the transient, or with ``Psi`` zero
    throughout (no perturbation to share).
    """
    keep = res.t >= transient
    if res.psi is None or not np.any(keep):
        return None
    psi_rms = float(np.sqrt(np.mean(res.psi[keep] ** 2)))
    if psi_rms == 0.0:
        return None
    G = plant.gravity_load(res.t[keep], res.q[keep])
    return float(np.sqrt(np.mean(G**2)) / psi_rms)


def _warnings(
    s: Scenario, plant_class: type[Plant], summary: RigSummary, platform: StewartPlatform, reference: PoseReference
) -> tuple[str, ...]:
    """What the rig cannot do on this scenario, said before the run, and rig fields set that the plant ignores.

    The rig's own problems on the fields this plant uses, then the plant's (valve speed on the
    hydraulic plant), each naming the field and a value that would do.
    """
    t = np.arange(0.0, s.duration + 1e-9, s.dt)
    poses, rates, _ = pose_samples(reference, t)
    speeds = np.einsum("nij,nj->ni", platform.leg_jacobian(poses), rates)
    out = [str(p) for p in summary.problems if plant_class.uses_field(p.field)]
    out += plant_class.sizing_warnings(summary, speeds)
    out += _motion_warnings(s)
    unused = [name for name in changed_rig_fields(s.rig) if not plant_class.uses_field(name)]
    if unused:
        out.append(f"{', '.join(unused)} set but not used by the {s.plant} plant (its results do not depend on them)")
    return tuple(out)


def _motion_warnings(s: Scenario) -> list[str]:
    """The control period against the motion: the designed surface ``c = 0.2 / T`` should be twice as fast as the motion."""
    freqs = [c.frequency for comps in s.motion.axes.values() for c in comps if c.amplitude != 0.0]
    f_max = max(freqs, default=0.0)
    c = surface_slope(s.dt)
    if 2.0 * math.pi * f_max <= 0.5 * c:
        return []
    need = DesignSpec().surface_per_sample / (4.0 * math.pi * f_max)
    return [
        f"dt = {s.dt:g} s: at most {need:.2g} needed for the designed sliding surface (c = 0.2 / dt = {c:.3g} 1/s)"
        f" to be twice as fast as the motion's {f_max:g} Hz (the sliding controllers lag it otherwise)"
    ]


def changed_rig_fields(rig: Rig) -> dict[str, Any]:
    """The actuator and hydraulics fields of ``rig`` that differ from the reference rig's, as ``part.field``."""
    ref = BUILTIN_RIGS["reference"]
    out: dict[str, Any] = {}
    for part in ("actuator", "hydraulics"):
        mine, theirs = getattr(rig, part), getattr(ref, part)
        for f in fields(mine):
            a, b = getattr(mine, f.name), getattr(theirs, f.name)
            if not np.array_equal(np.asarray(a), np.asarray(b)):
                out[f"{part}.{f.name}"] = np.asarray(a).tolist() if isinstance(a, np.ndarray) else a
    return out


def run(
    s: Scenario,
    controller: str,
    *,
    setup: Setup | None = None,
    controllers: ControllerRegistry | None = None,
    options: dict[str, Any] | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> SimulationResult:
    """Simulate one registered controller on a scenario.

    Args:
        s: The scenario.
        controller: A registered name (``smc``, ``smc-fan``, ``smc-spo``, ``ctc``, ``pid`` or a user's).
        setup: A prebuilt :func:`build` (saves rebuilding for several controllers).
        controllers: Registry to look the name up in (default: :func:`registry`).
        options: Keyword options for the controller's factory (gains, presets).
        progress: ``progress(k, n)`` after each sample.
    """
    setup = setup if setup is not None else build(s)
    ctrl = make_controller(s, controller, setup, controllers, options)
    res = simulate(
        setup.plant,
        ctrl,
        setup.reference,
        s.duration,
        dt=s.dt,
        sensor=Sensor(s.sensor_noise, s.sensor_resolution),
        seed=s.seed,
        nominal=setup.nominal,
        steps_per_sample=None if s.steps_per_sample == "auto" else int(s.steps_per_sample),
        progress=progress,
    )
    return finish_run(res, s, setup, controller)


def run_together(
    s: Scenario,
    names: list[str] | tuple[str, ...],
    *,
    setup: Setup | None = None,
    controllers: ControllerRegistry | None = None,
    options: dict[str, dict[str, Any] | None] | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> tuple[dict[str, SimulationResult], dict[str, SimulationError]]:
    """Simulate several registered controllers on a scenario in one batch (:func:`~stewart_pin.simulation.batch.simulate_batch`).

    Each run equals :func:`run`'s of the same controller bit for bit (a test checks); the batch
    steps them in lockstep, so their plant's evaluations share one compiled loop.

    Args:
        s: The scenario.
        names: Registered controller names, each once.
        setup: A prebuilt :func:`build`.
        controllers: Registry to look the names up in (default: :func:`registry`).
        options: Controller name -> factory options.
        progress: ``progress(k, n)`` after each sample of the batch.

    Returns:
        ``(results, errors)``: name -> result (a failed run's partial result, as
        :class:`~stewart_pin.errors.SimulationError` carries it), and name -> error of the runs that failed.
    """
    if len(set(names)) != len(names):
        raise InputError("controllers", f"each controller once, got {list(names)}")
    setup = setup if setup is not None else build(s)
    sensor = Sensor(s.sensor_noise, s.sensor_resolution)
    runs = [
        BatchRun(
            setup.plant,
            make_controller(s, name, setup, controllers, (options or {}).get(name)),
            setup.reference,
            sensor,
            s.seed,
            setup.nominal,
        )
        for name in names
    ]
    steps = None if s.steps_per_sample == "auto" else int(s.steps_per_sample)
    batch = simulate_batch(runs, s.duration, dt=s.dt, steps_per_sample=steps, progress=progress)
    results: dict[str, SimulationResult] = {}
    errors: dict[str, SimulationError] = {}
    for name, res, err in zip(names, batch.results, batch.errors):
        del res.meta["batch_size"]  # a run's record is the same however it was stepped
        if err is None:
            results[name] = finish_run(res, s, setup, name)
        else:
            results[name], errors[name] = res, err
    return results, errors


def make_controller(
    s: Scenario,
    controller: str,
    setup: Setup,
    controllers: ControllerRegistry | None = None,
    options: dict[str, Any] | None = None,
) -> Any:
    """The registered controller ``controller`` as :func:`run` builds it for the scenario (its table, then ``options``)."""
    reg = controllers if controllers is not None else registry()
    spec = reg.spec(controller)
    opts = {**spec.options_from_data(s.controller.get(controller, {})), **(options or {})}
    if spec.needs_model:
        opts.update(platform=setup.platform, actuator=setup.actuator)
    return reg.create(controller, setup.nominal, s.dt, limits=setup.limits, **opts)


def finish_run(res: SimulationResult, s: Scenario, setup: Setup, controller: str) -> SimulationResult:
    """What :func:`run` adds to a completed run's ``meta``: the names, the gravity share of ``Psi``, the rig."""
    res.meta["controller"] = controller
    res.meta["scenario"] = s.name
    res.meta["psi_gravity_share"] = gravity_share(setup.plant, res, s.transient)
    res.meta["u_max"] = setup.rig.u_max
    res.meta["rig"] = setup.rig.describe()
    return res
