"""Batched runs equal their single runs bit for bit; failures leave the batch with their partial result.

Bit for bit, not within a tolerance: the batch calls the same compiled kernels and Pinocchio
functions on the same numbers in the same order as :func:`simulate`, so any difference is a bug
(a chattering loop would turn a 1e-16 difference into millimetres within seconds, hiding nothing).
"""

from __future__ import annotations

import collections
import json

import numpy as np
import pytest
from stewart_pin.analysis.runs import build, identified_key, make_controller, registry
from stewart_pin.analysis.scenario import BUILTIN, scenario_from_dict
from stewart_pin.analysis.sweep import MAX_TASK_BATCH, default_batch, monte_carlo_runs, run_batch, run_spec, sweep
from stewart_pin.control.batching import Batchable

import stewart_pin.simulation.batch as batch_module
from stewart_pin import HydraulicActuator, NominalModel
from stewart_pin.errors import InputError, SimulationError, StrokeLimitError
from stewart_pin.jit import data_address
from stewart_pin.model.nominal import perturbation_from_input, perturbation_rows
from stewart_pin.simulation import Sensor, simulate
from stewart_pin.simulation.batch import MAX_BATCH, BatchRun, _BatchPlant, batch_derivative, simulate_batch
from stewart_pin.simulation.plants import EndStops, HydraulicPlant, LinearPlant
from stewart_pin.simulation.plants.kernels import batch_kinematics, batch_leg_acceleration, linear_forward_batch

SERIES = ("t", "q", "qd", "l", "ld", "l_measured", "q_ref", "l_ref", "ld_ref", "ldd_ref", "u", "u_applied")


def _same(a, b) -> None:
    """Two results equal bit for bit: every series, Psi, every internal, the status, message and final state."""
    assert len(a) == len(b)
    for name in SERIES:
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)
    if b.psi is None:
        assert a.psi is None
    else:
        np.testing.assert_array_equal(a.psi, b.psi)
    assert set(a.internals) == set(b.internals)
    for name in b.internals:
        np.testing.assert_array_equal(a.internals[name], b.internals[name], err_msg=name)
    for key in ("status", "message", "samples", "steps_per_sample", "seed", "dt", "duration"):
        assert a.meta[key] == b.meta[key], key
    np.testing.assert_array_equal(a.final_state, b.final_state)


class FullOpen:
    """Every valve fully open from ``after`` s on: the legs run into their stroke limits."""

    def __init__(self, after: float) -> None:
        self.after = after

    def step(self, t, lengths, reference):  # noqa: ANN001, ANN201
        return np.full(6, 10.0 if t >= self.after else 0.0)


class Raises:
    """A controller that fails at its 30th sample."""

    def __init__(self) -> None:
        self.k = 0

    def step(self, t, lengths, reference):  # noqa: ANN001, ANN201
        self.k += 1
        if self.k == 30:
            raise RuntimeError("a controller's own bug")
        return np.zeros(6)


def _single(run: BatchRun, duration: float, dt: float):  # noqa: ANN202
    try:
        return simulate(run.plant, run.controller, run.reference, duration, dt=dt, sensor=run.sensor,
                        seed=run.seed, nominal=run.nominal, q0=run.q0)  # fmt: skip
    except SimulationError as exc:
        return exc.partial


def _runs(plant: str, names: list[str], duration: float, noise: float = 2e-6) -> tuple[list, list, float]:
    """Two sets of the same runs (fresh controllers each): one per registered name on its own payload and seed.

    The runs share their nominal machine, so a hydraulic nominal model is identified once (``nominals``).
    """
    base = BUILTIN["paper"].replace(duration=duration, transient=0.5, plant=plant, sensor_noise=noise)
    a, b = [], []
    known: dict = {}
    for i, name in enumerate(names):
        s = base.replace(payload_mass=120.0 + 23.0 * i, ksv_error=0.02 * (i % 5) - 0.04, seed=7 + i)
        setup = build(s, nominals=known)
        for out in (a, b):
            c = make_controller(s, name, setup)
            out.append(BatchRun(setup.plant, c, setup.reference, Sensor(s.sensor_noise), s.seed, setup.nominal))
    return a, b, base.dt


@pytest.mark.parametrize("plant, duration", [("linear", 1.2), ("hydraulic", 2.5)])  # long enough to reach a stop
def test_every_registered_controller_in_a_batch_equals_its_single_run_with_failures_among_them(plant, duration):
    names = registry().names()
    batch_runs, single_runs, dt = _runs(plant, names, duration)
    setup = build(BUILTIN["paper"].replace(plant=plant, duration=duration, transient=0.5), nominals={})
    for extra in (FullOpen(0.3), Raises()):  # a run that leaves its stroke, one whose controller raises
        batch_runs.append(BatchRun(setup.plant, extra, setup.reference, None, 0, setup.nominal))
        single_runs.append(BatchRun(setup.plant, type(extra)(*([0.3] if isinstance(extra, FullOpen) else [])),
                                    setup.reference, None, 0, setup.nominal))  # fmt: skip
    res = simulate_batch(batch_runs, duration, dt=dt)
    assert res.batched == len(batch_runs)  # none ran alone: the lockstep loop itself is what is checked
    for r, one, err in zip(res.results, single_runs, res.errors):
        _same(r, _single(one, duration, dt))
        assert (err is None) == (r.meta["status"] == "completed")
    assert res.failed == [len(names), len(names) + 1]
    assert isinstance(res.errors[len(names)].__cause__, StrokeLimitError)
    assert "a controller's own bug" in res.errors[len(names) + 1].args[0]
    assert res.errors[len(names)].partial is res.results[len(names)]


def test_a_run_without_a_nominal_model_that_fails_in_its_first_stage_counts_its_row_as_simulate_does():
    setup = build(BUILTIN["paper"].replace(duration=1.0, transient=0.5))
    outside = setup.platform.home_pose.copy()
    outside[2] += 0.5  # far above the stroke: the first derivative refuses it
    mk = lambda: [BatchRun(setup.plant, FullOpen(0.0), setup.reference, q0=outside),  # noqa: E731
                  BatchRun(setup.plant, FullOpen(0.2), setup.reference),
                  BatchRun(setup.plant, FullOpen(0.2), setup.reference, nominal=setup.nominal, q0=outside)]  # fmt: skip
    res = simulate_batch(mk(), 1.0)
    for r, one in zip(res.results, mk()):
        _same(r, _single(one, 1.0, 0.01))
    assert res.failed == [0, 1, 2]
    assert [len(r) for r in res.results][::2] == [1, 0]  # without a nominal model the row is counted, with one not


def test_runs_without_a_batch_form_run_alone_and_still_equal_simulate():
    setup = build(BUILTIN["paper"].replace(duration=0.6, transient=0.2))
    stops = LinearPlant(setup.platform, setup.actuator, end_stops=EndStops())
    wind = LinearPlant(setup.platform, setup.actuator, disturbance=lambda t: np.array([0, 0, 50.0 * t, 0, 0, 0]))
    assert stops.batch_form() is None and wind.batch_form() is None and setup.plant.batch_form() is not None
    runs = [BatchRun(p, FullOpen(0.2), setup.reference, None, 0, setup.nominal) for p in (stops, wind, setup.plant)]
    again = [BatchRun(p, FullOpen(0.2), setup.reference, None, 0, setup.nominal) for p in (stops, wind, setup.plant)]
    res = simulate_batch(runs, 0.6)
    assert res.batched == 1
    for r, one in zip(res.results, again):
        _same(r, _single(one, 0.6, 0.01))


def test_runs_whose_plants_need_different_steps_step_in_groups_each_equal_to_its_single_run():
    light = build(BUILTIN["paper"].replace(plant="hydraulic", payload_mass=0.0, duration=0.5, transient=0.2))
    heavy = build(BUILTIN["paper"].replace(plant="hydraulic", payload_mass=400.0, duration=0.5, transient=0.2))
    steps = (light.plant.steps_per_sample(0.01), heavy.plant.steps_per_sample(0.01))
    mk = lambda st: BatchRun(st.plant, make_controller(st.scenario, "smc", st), st.reference, None, 0, st.nominal)  # noqa: E731
    res = simulate_batch([mk(light), mk(heavy), mk(light)], 0.5)
    for r, st in zip(res.results, (light, heavy, light)):
        _same(r, _single(mk(st), 0.5, 0.01))
    assert [r.meta["steps_per_sample"] for r in res.results] == [steps[0], steps[1], steps[0]]


@pytest.mark.parametrize("cls", [LinearPlant, HydraulicPlant])
def test_the_batch_derivative_equals_each_plants_held_derivative_bit_for_bit(cls, platform):
    rng = np.random.default_rng(5)
    plants = [cls(platform) for _ in range(5)]
    home = plants[0].initial_state(platform.home_pose)
    X = np.tile(home, (5, 1))
    X[:, :6] += rng.normal(0.0, [0.02, 0.02, 0.02, 0.03, 0.03, 0.03], (5, 6))
    X[:, 6:12] = rng.normal(0.0, 0.1, (5, 6))
    U = rng.uniform(-10, 10, (5, 6))
    out = batch_derivative(plants, X, U)
    for i, p in enumerate(plants):
        np.testing.assert_array_equal(out[i], p.held_derivative(0.0, X[i].copy(), p.hold(U[i])))


def test_the_batch_derivative_refuses_what_it_cannot_batch(platform):
    p = LinearPlant(platform)
    with pytest.raises(InputError, match="batch form"):
        batch_derivative([p, LinearPlant(platform, end_stops=EndStops())], np.zeros((2, 12)), np.zeros((2, 6)))
    with pytest.raises(InputError, match=r"\(2, 12\)"):
        batch_derivative([p, p], np.zeros((3, 12)), np.zeros((2, 6)))
    x = p.initial_state(platform.home_pose)
    far = x.copy()
    far[2] += 1.0
    with pytest.raises(StrokeLimitError):
        batch_derivative([p, p], np.stack([x, far]), np.zeros((2, 6)))


def test_bad_batches_are_refused_before_any_run(platform):
    setup = build(BUILTIN["paper"].replace(duration=0.2, transient=0.1))
    c = FullOpen(1.0)
    ok = BatchRun(setup.plant, c, setup.reference)
    with pytest.raises(InputError, match="at least one"):
        simulate_batch([], 0.2)
    with pytest.raises(InputError, match="share one controller"):
        simulate_batch([ok, BatchRun(setup.plant, c, setup.reference)], 0.2)
    with pytest.raises(InputError, match=r"runs\[1\]"):
        simulate_batch([ok, "a run"], 0.2)  # type: ignore[list-item]
    with pytest.raises(InputError, match="duration"):
        simulate_batch([ok], 0.205)
    with pytest.raises(InputError, match=str(MAX_BATCH)):
        simulate_batch([ok] * (MAX_BATCH + 1), 0.2)


MC = {"payload_mass": (100.0, 400.0), "ksv_error": (-0.2, 0.2), "friction_scale": (0.5, 2.0)}


@pytest.mark.slow
@pytest.mark.parametrize(
    "plant, names, n", [("linear", ["smc-fan", "pid", "ctc"], 3), ("hydraulic", ["smc", "smc-fan"], 2)]
)
def test_a_batch_of_sweep_specs_writes_the_records_run_spec_writes(plant, names, n):
    """The hydraulic runs share one identified nominal model in the batch, and still equal their own builds'."""
    base = BUILTIN["paper"].replace(duration=1.5, transient=0.5, plant=plant)
    specs = [s.to_dict() for s in monte_carlo_runs(base, MC, names, n, 11)]
    specs.append({**specs[0], "key": "bad-0", "scenario": {**specs[0]["scenario"], "payload_mass": 1e6}})
    batched = run_batch(specs)
    alone = [run_spec(s) for s in specs]
    assert [json.dumps(r, sort_keys=True) for r in batched] == [json.dumps(r, sort_keys=True) for r in alone]
    assert batched[-1]["status"] == "failed" and batched[0]["status"] == "completed"


@pytest.mark.slow
def test_a_sweeps_records_do_not_depend_on_its_batch_size_or_workers(tmp_path):
    base = BUILTIN["heave"].replace(duration=1.0, transient=0.3)
    runs = monte_carlo_runs(base, MC, ["smc"], 8, 3)
    seeds = [r.scenario["seed"] for r in runs]
    assert len(set(seeds)) == len(seeds)  # every run its own seed
    got = {}
    for batch, workers in ((1, 1), (3, 1), (8, 2), (None, 2)):
        res = sweep(runs, tmp_path / f"b{batch}-w{workers}", batch=batch, workers=workers, summary=False)
        got[(batch, workers)] = [json.dumps(r, sort_keys=True) for r in res.records]
    first = next(iter(got.values()))
    assert all(v == first for v in got.values())


@pytest.mark.slow
@pytest.mark.parametrize("batch", [1, 2])
def test_a_hydraulic_sweep_identifies_its_nominal_model_once_and_its_records_are_the_tasks_own(
    tmp_path, monkeypatch, batch
):
    """Four runs of two nominal machines (two nominal payloads) in tasks of one or two runs: two
    identifications, made before the tasks, where each task made its own before; the records the same
    as run_spec's alone."""
    from concurrent.futures import ThreadPoolExecutor

    import stewart_pin.analysis.runs as runs_module

    base = BUILTIN["paper"].replace(duration=0.5, transient=0.2, plant="hydraulic")
    runs = monte_carlo_runs(base, {"ksv_error": (-0.1, 0.1)}, ["smc"], 2, 5)
    runs += monte_carlo_runs(base.replace(nominal_payload_mass=200.0), {"ksv_error": (-0.1, 0.1)}, ["smc"], 2, 6)
    calls = []
    real = runs_module.identify_nominal
    monkeypatch.setattr(runs_module, "identify_nominal", lambda *a, **k: calls.append(1) or real(*a, **k))
    with ThreadPoolExecutor(1) as ex:  # in this process, so the identifications are counted
        res = sweep(runs, tmp_path / "once", executor=ex, batch=batch, summary=False)
    assert len(calls) == 2
    alone = [run_spec(r.to_dict()) for r in runs]  # each builds, and identifies, on its own
    assert len(calls) == 6
    assert [json.dumps(r, sort_keys=True) for r in res.records] == [json.dumps(r, sort_keys=True) for r in alone]
    assert all(r["status"] == "completed" for r in alone)


@pytest.mark.slow
def test_identified_nominals_skips_analytic_scenarios_and_specs_that_cannot_be_built():
    """The linear plant's model is analytic (nothing to identify); a spec whose build fails (a payload the legs
    cannot hold) is left to its task, and the next spec of the same nominal machine is identified instead."""
    from stewart_pin.analysis.sweep import identified_nominals

    base = BUILTIN["paper"].replace(duration=0.5, transient=0.2)
    assert identified_nominals(monte_carlo_runs(base, MC, ["smc"], 2, 1)) == {}
    good = monte_carlo_runs(base.replace(plant="hydraulic"), {"ksv_error": (-0.1, 0.1)}, ["smc"], 1, 2)
    bad = monte_carlo_runs(base.replace(plant="hydraulic", payload_mass=1e6), {"ksv_error": (-0.1, 0.1)}, ["smc"], 1, 2)
    known = identified_nominals([*bad, *good])
    (key,) = known
    assert key == identified_key(scenario_from_dict(good[0].scenario, good[0].key))
    assert known[key].source == "identified"


def test_the_default_batch_keeps_four_tasks_per_worker_and_at_most_64_runs(tmp_path):
    assert default_batch(10_000, 2) == 64 == MAX_TASK_BATCH == batch_module.LOCKSTEP_RUNS  # one lockstep
    assert default_batch(64, 2) == 8
    assert default_batch(3, 2) == 1
    with pytest.raises(InputError, match="batch"):
        sweep([], tmp_path / "out", batch=0)
    assert not (tmp_path / "out").exists()  # refused before anything is written


def test_a_batch_of_one_with_the_default_seed_and_noise_equals_simulate_and_reports_its_progress():
    setup = build(BUILTIN["paper"].replace(duration=0.3, transient=0.1))
    sensor = Sensor(noise=1e-5)
    seen = []
    mk = lambda: make_controller(setup.scenario, "smc", setup)  # noqa: E731
    res = simulate_batch([BatchRun(setup.plant, mk(), setup.reference, sensor)], 0.3,
                         progress=lambda k, n: seen.append((k, n)))  # fmt: skip
    _same(res.results[0], simulate(setup.plant, mk(), setup.reference, 0.3, sensor=sensor))  # simulate's seed 0
    assert seen == [(k, 30) for k in range(1, 31)]
    assert res.batched == 1 and res.errors == [None] and res.results[0].meta["batch_size"] == 1


def _alike(plant: str, name: str, n: int, duration: float) -> tuple[list, list, float]:
    """``n`` Monte-Carlo runs of one controller, their controllers alike (one nominal model, one design), twice."""
    base = BUILTIN["paper"].replace(duration=duration, transient=0.5, plant=plant, sensor_noise=2e-6)
    a, b, nominals = [], [], {}
    for spec in monte_carlo_runs(base, MC, [name], n, 5):
        s = base.replace(**{k: spec.scenario[k] for k in (*MC, "seed")})
        setup = build(s, nominals=nominals)
        for out in (a, b):
            out.append(BatchRun(setup.plant, make_controller(s, name, setup), setup.reference,
                                Sensor(s.sensor_noise), s.seed, setup.nominal))  # fmt: skip
    return a, b, base.dt


BATCHABLE = [n for n in registry().names() if n != "ctc"]


@pytest.mark.parametrize(
    "plant, name, duration",
    [("linear", n, 1.2) for n in BATCHABLE] + [("hydraulic", n, 1.0) for n in ("smc-fan", "smc-eso", "pid")],
)
def test_alike_controllers_step_as_one_batched_form_and_each_run_still_equals_its_single_run(plant, name, duration):
    batch_runs, single_runs, dt = _alike(plant, name, 3, duration)
    res = simulate_batch(batch_runs, duration, dt=dt)
    # the runs whose plants take the same RK4 steps (a lockstep group) share one batched controller
    steps = collections.Counter(r.plant.steps_per_sample(dt) for r in batch_runs)
    assert res.vectorised == sum(c for c in steps.values() if c > 1) >= 2
    for r, one in zip(res.results, single_runs):
        _same(r, _single(one, duration, dt))
    assert len({r.l[-1].tobytes() for r in res.results}) == 3  # the runs differ (payload, K_sv, friction, noise)


class Blows(Batchable):
    """A batchable controller: a sinusoidal valve command, its state NaN once leg 1 reads above ``limit``."""

    dt = 0.01

    def __init__(self, limit: float) -> None:
        self.limit = limit

    def reset(self, t, lengths):  # noqa: ANN001, ANN201
        self.x = np.zeros(np.shape(lengths))

    def step(self, t, lengths, reference):  # noqa: ANN001, ANN201
        y = self._vector(lengths, "lengths")
        self.x = np.where(y[..., :1] > self.limit, np.nan, self.x)
        u = 0.5 * np.sin(20 * t) + self.x
        self._check(t, y, (y, y, y), x=self.x, u=u)
        return u


@pytest.mark.parametrize("payloads", [(100.0, 400.0, 100.0), (100.0, 400.0, 400.0)])
def test_a_run_whose_batched_controller_fails_stops_with_its_single_runs_error_and_the_others_go_on(payloads):
    """Two light runs fail and one goes on, or one fails and two go on (their commands row by row)."""
    base = BUILTIN["paper"].replace(duration=0.6, transient=0.1)
    setups = [build(base.replace(payload_mass=m)) for m in payloads]  # the light ones rise 1.5 mm
    l1 = setups[0].platform.leg_lengths(setups[0].reference.pose(0.0)[0])[0]
    mk = lambda: [BatchRun(s.plant, Blows(l1 + 1e-3), s.reference) for s in setups]  # noqa: E731
    shared, own = simulate_batch(mk(), 0.6), simulate_batch(mk(), 0.6, share_controllers=False)
    assert shared.vectorised == 3 and own.vectorised == 0
    singles = [_single(r, 0.6, 0.01) for r in mk()]
    for a, b, c in zip(shared.results, own.results, singles):
        _same(a, c)
        _same(b, c)
    assert [str(e) for e in shared.errors] == [str(e) for e in own.errors]
    assert shared.failed, "the limit was never crossed: the test checks nothing"
    assert shared.failed == [i for i, m in enumerate(payloads) if m == 100.0]  # the light ones
    assert len(shared.failed) < 3 and all(
        "controller state x is not finite" in str(shared.errors[i]) for i in shared.failed
    )


class Breaks(Batchable):
    """A batchable controller whose ``reset``, ``step`` or ``report`` raises at sample ``at`` (0.1 V on every valve till then)."""

    dt = 0.01

    def __init__(self, where: str, at: int) -> None:
        self.where, self.at, self.k = where, at, 0

    def reset(self, t, lengths):  # noqa: ANN001, ANN201
        if self.where == "reset":
            raise RuntimeError("reset broke")

    def step(self, t, lengths, reference):  # noqa: ANN001, ANN201
        self.k += 1
        if self.where == "step" and self.k > self.at:
            raise RuntimeError("step broke")
        self.q = np.array(reference.q)  # reported: each run's pose reference reaches it
        return np.full(np.shape(lengths), 0.1)

    def report(self):  # noqa: ANN201
        if self.where == "report" and self.k > self.at:
            raise RuntimeError("report broke")
        return {"k": np.full(self.q.shape, float(self.k)), "q_ref": self.q}


class Reports(Batchable):
    """A batchable controller reporting one number per run, and a vector whose length changes at sample ``at``."""

    dt = 0.01

    def __init__(self, at: int) -> None:
        self.at, self.k = at, 0

    def step(self, t, lengths, reference):  # noqa: ANN001, ANN201
        self.k += 1
        self.y = np.array(lengths)
        return np.full(np.shape(lengths), 0.1)

    def report(self):  # noqa: ANN201
        rows = np.shape(self.y)[:-1]  # () for a run, (n,) for a batch
        width = 6 if self.k <= self.at else 3
        return {"count": np.full(rows, float(self.k)), "part": self.y[..., :width]}


def test_a_shared_controllers_report_of_one_number_per_run_is_recorded_and_a_changed_shape_stops_each_run():
    setup = build(BUILTIN["paper"].replace(duration=0.2, transient=0.1))
    mk = lambda at: [BatchRun(setup.plant, Reports(at), setup.reference, seed=i) for i in range(3)]  # noqa: E731
    res = simulate_batch(mk(10**6), 0.2)  # never changes: one number per run and sample, recorded
    assert res.vectorised == 3 and not res.failed
    for r, one in zip(res.results, mk(10**6)):
        _same(r, _single(one, 0.2, 0.01))
        np.testing.assert_array_equal(r.internals["count"], np.arange(1, 21, dtype=float))
    res = simulate_batch(mk(5), 0.2)  # the vector shrinks after sample 5: each run stops, naming both shapes
    assert res.failed == [0, 1, 2]
    for err, one in zip(res.errors, mk(5)):
        assert "report['part']" in str(err) and "has shape (3,), earlier samples (6,)" in str(err), str(err)
        with pytest.raises(SimulationError) as single:  # the single run stops with the same words
            simulate(one.plant, one.controller, one.reference, 0.2, dt=0.01, seed=one.seed)
        assert str(single.value) == str(err)


@pytest.mark.parametrize("where", ["reset", "step", "report"])
def test_a_shared_controller_that_raises_stops_each_of_its_runs_as_its_own_would(where):
    setup = build(BUILTIN["paper"].replace(duration=0.3, transient=0.1))
    mk = lambda: [BatchRun(setup.plant, Breaks(where, 12), setup.reference, seed=i) for i in range(3)]  # noqa: E731
    # (the record's internals include each run's q reference as the controller saw it)
    res = simulate_batch(mk(), 0.3)
    assert res.vectorised == 3 and res.failed == [0, 1, 2]
    for r, one in zip(res.results, mk()):
        _same(r, _single(one, 0.3, 0.01))
    assert all(f"{where} broke" in str(e) for e in res.errors)


class _ClippedPlant(LinearPlant):
    """A subclass that changes what it holds: the batch must use its own ``hold``, not LinearPlant's arithmetic."""

    def hold(self, u, previous=None):  # noqa: ANN001, ANN201
        held = super().hold(u, previous)
        return held._replace(value=0.5 * held.value)


@pytest.mark.parametrize("cls", [LinearPlant, HydraulicPlant, _ClippedPlant])
def test_the_batch_hold_form_equals_each_plants_applied_command_and_hold_bit_for_bit(cls, platform):
    # runs with their own valve gain and limit, commands inside and past saturation: row by row, the
    # same numbers as the plant's own two calls (any rounding difference would grow in a chattering loop)
    actuators = [HydraulicActuator(K_sv=k, u_max=m) for k, m in ((2000.0, 10.0), (1700.0, 4.0), (2300.0, 7.5))]
    plants = [cls(platform, actuator=a) if cls is HydraulicPlant else cls(platform, a) for a in actuators]
    U = np.array(
        [[12.0, -3.0, 0.1, -11.0, 9.99, 0.0], [5.0, -5.0, 3.9, -4.1, 0.0, 1e-9], [-8.0, 7.5, -7.5, 7.6, 2.0, -2.0]]
    )
    idx = np.array([2, 0], dtype=np.int64)
    applied, held = type(plants[0]).batch_hold_form(plants)(idx, U)
    assert applied.shape == held.shape == (2, 6)
    for j, i in enumerate(idx):
        np.testing.assert_array_equal(applied[j], plants[i].applied_command(U[i]))
        np.testing.assert_array_equal(held[j], plants[i].hold(U[i]).value)
    assert np.abs(applied).max() <= 10.0  # saturated at each run's own limit
    np.testing.assert_array_equal(applied[0], np.clip(U[2], -7.5, 7.5))


def test_the_batch_leg_acceleration_and_psi_rows_equal_the_single_runs_bit_for_bit(platform):
    # the leg accelerations J qdd + Jdot qd and Psi of Eq. 22, one row per run, against the single path's
    # functions on each row, and J qdd + Jdot qd against the dense product to rounding
    d = platform.dynamics
    rng = np.random.default_rng(3)
    plants = [LinearPlant(platform, HydraulicActuator()) for _ in range(3)]
    X = np.array([np.r_[platform.home_pose + rng.normal(0, 0.01, 6), rng.normal(0, 0.05, 6)] for _ in range(3)])
    K = np.zeros_like(X)
    K[:, 6:12] = rng.normal(0, 1.0, (3, 6))
    bp = _BatchPlant(plants)
    idx = np.arange(3, dtype=np.int64)
    assert batch_kinematics(idx, X, bp.floats, bp.ints, bp.work, bp.ok) == 0
    out = np.zeros((3, 6))
    batch_leg_acceleration(idx, bp.work, d._nq, d._nv, d.kernel_rows, K, out)
    nominal = NominalModel(M_TL=np.array([90.0, 95, 100, 105, 110, 115]), C_TL=np.full(6, 1500.0), K_sv=2000.0)
    psi = perturbation_rows(nominal.K_sv, nominal.M_TL, nominal.C_TL, X[:, :6], bp.work[:, -12:-6], out)
    for i in range(3):
        work = d.workspace()
        assert work.kinematics(X[i])
        ldd = work.leg_acceleration(K[i, 6:12])
        np.testing.assert_array_equal(out[i], ldd)
        np.testing.assert_allclose(ldd, work.S[d.kernel_rows] @ K[i, 6:12] + work.legs[2], rtol=0, atol=1e-12)
        np.testing.assert_array_equal(psi[i], perturbation_from_input(nominal, X[i, :6], work.legs[1], ldd))


class _Refusing(LinearPlant):
    """A plant of its own batch form that refuses to hold a saturating command (a user's plant may refuse one)."""

    def batch_form(self):  # noqa: ANN201
        return linear_forward_batch, (self._force_par, self._M_A)

    def hold(self, u, previous=None):  # noqa: ANN001, ANN201
        if np.abs(u).max() >= self.actuator.u_max:
            raise InputError("u", f"{np.abs(u).max():.1f} V saturates the valve")
        return super().hold(u, previous)


def test_a_plant_that_refuses_to_hold_a_command_stops_its_run_as_simulate_does_and_the_others_go_on():
    # the batch's held commands come from the plant class's batch hold form: when one plant refuses,
    # each run's own hold says which, with simulate's message; the runs it accepts go on
    setup = build(BUILTIN["paper"].replace(duration=0.6, transient=0.2))
    refusing = _Refusing(setup.platform, setup.actuator)
    mk = lambda: [BatchRun(refusing, FullOpen(0.3), setup.reference, nominal=setup.nominal),  # noqa: E731
                  BatchRun(refusing, FullOpen(10.0), setup.reference, nominal=setup.nominal)]  # fmt: skip
    res = simulate_batch(mk(), 0.6)
    assert res.batched == 2
    for r, one in zip(res.results, mk()):
        _same(r, _single(one, 0.6, 0.01))
    assert res.failed == [0]
    assert "plant failed to hold the command at 0.3000 s: " in res.errors[0].args[0]
    assert "saturates the valve" in res.errors[0].args[0] and len(res.results[0]) == 30


@pytest.mark.quick
def test_the_batch_reads_each_runs_pinocchio_buffers_by_address_and_refuses_another_layout(platform):
    """The force kernels read each run's mass matrix and bias where Pinocchio wrote them (by address):
    the address is the buffer's own, and an array laid out otherwise is refused, not read wrong."""
    d = platform.dynamics
    data = d.model.createData()
    nv = d._nv
    assert data_address(data.M, (nv, nv), "F") == data.M.ctypes.data  # the same buffer at every access
    assert data_address(data.M, (nv, nv), "F") == data.M.ctypes.data
    for bad, shape, order in (
        (np.zeros((nv, nv)), (nv, nv), "F"),  # C order where F is read
        (np.zeros((nv, nv), order="F")[:-1], (nv - 1, nv), "F"),  # a strided view
        (np.zeros(nv, dtype=np.float32), (nv,), "C"),
        (np.zeros(nv + 1), (nv,), "C"),
    ):
        with pytest.raises(InputError, match="read by address"):
            data_address(bad, shape, order)


def test_a_group_larger_than_a_lockstep_is_stepped_in_chunks_each_run_its_single_run(monkeypatch):
    """Past ``LOCKSTEP_RUNS`` alike runs the batch steps chunks one after the other (their Pinocchio
    data stay in the cache); set to 2 here, five runs make chunks of 2, 2 and 1, one with a failing
    run, and every run still equals its single run bit for bit, in its place."""
    monkeypatch.setattr(batch_module, "LOCKSTEP_RUNS", 2)
    duration = 0.6
    batch_runs, single_runs, dt = _alike("linear", "smc-fan", 5, duration)
    setup = build(BUILTIN["paper"].replace(duration=duration, transient=0.1))
    batch_runs[3] = BatchRun(setup.plant, FullOpen(0.1), setup.reference)  # leaves its stroke
    single_runs[3] = BatchRun(setup.plant, FullOpen(0.1), setup.reference)
    chunks: list[int] = []
    res = simulate_batch(batch_runs, duration, dt=dt, progress=lambda k, n: chunks.append(k) if k == 1 else None)
    assert res.batched == 5 and len(chunks) == 3  # three locksteps, each counting from its first sample
    assert res.errors[3] is not None and all(res.errors[i] is None for i in (0, 1, 2, 4))
    for r, one in zip(res.results, single_runs):
        _same(r, _single(one, duration, dt))
