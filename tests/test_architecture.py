"""The package's shape: components added from one file, no import cycles, one interface per kind of component.

A plant, a metric and a controller are declared here, in the test file alone, and must reach
``compare``, ``sweep``, the table and the report with no edit of the package.
"""

from __future__ import annotations

import ast
import csv
import json
import os
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from stewart_pin.analysis import Metric, compare, default_metrics, format_table, load_scenario, sweep, sweep_runs
from stewart_pin.analysis.palette import controller_colours
from stewart_pin.analysis.runs import registry
from stewart_pin.control import GainError, default_registry

import stewart_pin as sp
from stewart_pin.errors import InputError
from stewart_pin.simulation import simulate
from stewart_pin.simulation.plants import LinearPlant, Plant, RigErrors, SwitchedPlant, default_plants
from stewart_pin.simulation.trajectory import SumOfSines

ROOT = Path(__file__).resolve().parents[1]
LAYERS = {"stewart_pin": "stewart_pin", "control": "stewart_pin.control", "analysis": "stewart_pin.analysis"}

#: Imports a function may make: optional extras (absent from a plain install), and the viewer
#: server, a script run in its own interpreter whose imports are its main's.
OPTIONAL_EXTRAS = {
    "distributed",
    "dask",
    "pandas",
    "xarray",
    "control",
    "playwright",
    "mujoco",
    "optuna",
    "fmpy",
    "pythonfmu",
}
SCRIPT_FILES = {"analysis/viewer_server.py"}


def _modules() -> dict[str, Path]:
    mods = {}
    for folder, pkg in LAYERS.items():
        for f in (ROOT / folder).rglob("*.py"):
            parts = [p for p in f.relative_to(ROOT / folder).with_suffix("").parts if p != "__init__"]
            mods[".".join([pkg, *parts])] = f
    return mods


def _edges(mods: dict[str, Path]) -> dict[str, set[str]]:
    graph: dict[str, set[str]] = {m: set() for m in mods}
    for m, f in mods.items():
        pkg = m if f.name == "__init__.py" else m.rsplit(".", 1)[0]
        for node in ast.walk(ast.parse(f.read_text())):
            names = []
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                base = node.module or ""
                if node.level:
                    up = pkg.split(".")[: len(pkg.split(".")) - node.level + 1]
                    base = ".".join(up + ([base] if base else []))
                names = [base] + [f"{base}.{a.name}" for a in node.names]
            for n in names:
                while n and n not in mods:
                    n = n.rsplit(".", 1)[0] if "." in n else ""
                if n and n != m and not m.startswith(n + ".") and not n.startswith(m + "."):
                    graph[m].add(n)
    return graph


def test_no_import_cycle_among_the_packages_modules():
    """Every import counts, type-checking ones too: a cycle is a module pair that cannot be read apart."""
    graph = _edges(_modules())
    seen: dict[str, int] = {}  # 1: on the path, 2: done

    def visit(m: str, path: list[str]) -> None:
        seen[m] = 1
        for n in graph[m]:
            if seen.get(n) == 1:
                raise AssertionError("import cycle: " + " -> ".join(path[path.index(n) :] + [n]))
            if n not in seen:
                visit(n, path + [n])
        seen[m] = 2

    for m in sorted(graph):
        if m not in seen:
            visit(m, [m])


def test_no_import_inside_a_function_but_of_an_optional_extra():
    found = []
    for f in _modules().values():
        rel = f.relative_to(ROOT).as_posix()
        if rel in SCRIPT_FILES:
            continue
        for fn in ast.walk(ast.parse(f.read_text())):
            if isinstance(fn, (ast.FunctionDef, ast.AsyncFunctionDef)):
                for node in ast.walk(fn):
                    if isinstance(node, (ast.Import, ast.ImportFrom)):
                        mod = node.module if isinstance(node, ast.ImportFrom) else node.names[0].name
                        if (mod or "").split(".")[0] not in OPTIONAL_EXTRAS:
                            found.append(f"{rel}:{node.lineno}: {ast.unparse(node)}")
    assert not found, "\n".join(found)


def test_the_model_and_the_controllers_never_import_each_other():
    graph = _edges(_modules())
    for m, deps in graph.items():
        if m.startswith("stewart_pin.control"):
            assert all(d.startswith("stewart_pin.control") for d in deps), (m, deps)
        elif not m.startswith("stewart_pin.analysis") and m != "stewart_pin.__main__":  # python -m stewart_pin: the CLI
            assert not any(d.startswith(("stewart_pin.control", "stewart_pin.analysis")) for d in deps), (m, deps)


# ------------------------------------------------------------------ components from a test file
class StiffSealsPlant(LinearPlant):
    """The linear plant with three times the rig's seal friction: a user's plant, one class."""

    name = "stiff-seals"
    description = "linear plant, seal friction x3"

    @classmethod
    def from_rig(cls, rig, platform, errors=RigErrors(), disturbance=None):
        return super().from_rig(rig, platform, replace(errors, friction_scale=3 * errors.friction_scale), disturbance)


class LegP:
    """A proportional leg controller with feed-forward of the nominal force: a user's controller."""

    def __init__(self, nominal, dt=0.01, *, limits, kp=2000.0):
        self.nominal, self.dt, self.limits, self.kp = nominal, dt, limits, kp

    def step(self, t, lengths, ref):
        u = self.kp * (ref.l - lengths) / np.asarray(self.nominal.K_sv) * 50.0
        return np.clip(u, -self.limits.u_max, self.limits.u_max)


def _rms_command(res, transient):
    return float(np.sqrt(np.mean(res.u[res.t >= transient] ** 2)))


@pytest.fixture
def user_components():
    default_plants.register(StiffSealsPlant)
    default_registry.register("leg-p", LegP, "proportional leg control", colour="#123456", options={"kp": float})
    default_metrics.register(
        Metric("u_rms_v", "RMS u [V]", "V", "RMS command", 1.0, ".3f", 9, True, compute=_rms_command)
    )
    try:
        yield
    finally:
        default_plants.unregister("stiff-seals")
        default_registry.unregister("leg-p")
        default_metrics.unregister("u_rms_v")


@pytest.mark.slow
def test_a_plant_metric_and_controller_declared_in_a_test_file_reach_compare_the_report_and_sweep(
    user_components, tmp_path
):
    s = load_scenario("paper").replace(
        duration=1.5, transient=0.5, plant="stiff-seals", controller={"leg-p": {"kp": 3000.0}}
    )
    c = compare(s, ["smc", "leg-p"], out=tmp_path / "cmp", workers=1)
    assert all(r.meta["plant"] == "stiff-seals" and r.completed for r in c.results.values())
    # the metric: computed for every run, a column of the table, in the JSON
    for name, r in c.results.items():
        assert c.metrics[name]["u_rms_v"] == pytest.approx(_rms_command(r, 0.5), rel=1e-12)
    assert "RMS u [V]" in format_table(c.metrics)
    data = json.loads((tmp_path / "cmp" / "comparison.json").read_text())
    assert data["controllers"]["leg-p"]["u_rms_v"] > 0
    # the controller: its declared colour everywhere, its scenario option applied
    assert controller_colours(["leg-p"])["leg-p"] == "#123456"
    assert "#123456" in (tmp_path / "cmp" / "report.html").read_text()
    assert registry().spec("leg-p").options_from_data({"kp": 3000.0}) == {"kp": 3000.0}
    # the plant differs from the linear one (three times the friction), so it was the one used
    lin = compare(s.replace(plant="linear"), ["leg-p"], workers=1)
    assert not np.array_equal(lin.results["leg-p"].q, c.results["leg-p"].q)
    # sweep: the user's plant and controller in worker processes, the metric in the summary
    runs = sweep_runs(s.replace(duration=1.0), {"payload_mass": [0.0, 250.0]}, ["leg-p"])
    result = sweep(runs, tmp_path / "sw", workers=1)
    assert [r["status"] for r in result.records] == ["completed", "completed"]
    assert all(r["metrics"]["u_rms_v"] > 0 for r in result.records)
    with open(tmp_path / "sw" / "summary.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert "u_rms_v" in rows[0] and float(rows[0]["u_rms_v"]) > 0


def test_a_registered_plant_is_a_plant_with_a_name():
    class Nameless(LinearPlant):
        name = ""

    with pytest.raises(InputError, match="name"):
        default_plants.register(Nameless)
    with pytest.raises(InputError, match="subclass of Plant"):
        default_plants.register(object)
    with pytest.raises(InputError, match="unknown plant 'nope'; known: linear, hydraulic"):
        default_plants.get("nope")
    with pytest.raises(InputError, match="already registered"):

        class Linear2(LinearPlant):
            name = "linear"

        default_plants.register(Linear2)


def test_a_scenario_names_only_a_registered_plant():
    with pytest.raises(sp.StewartError, match="registered plant"):
        load_scenario("paper").replace(plant="nope")


def test_simulate_takes_only_a_plant_and_checks_the_controllers_declared_period():
    platform = sp.StewartPlatform.from_urdf()
    ref = SumOfSines(tuple(platform.home_pose), {}, 0.0)

    class Zero:
        dt = 0.01

        def step(self, t, lengths, ref):
            return np.zeros(6)

    class NotAPlant:
        name, n_states, platform = "x", 12, None

    with pytest.raises(InputError, match="must be a stewart_pin.simulation.plants.Plant"):
        simulate(NotAPlant(), Zero(), ref, 0.1)
    plant = LinearPlant(platform)
    with pytest.raises(InputError, match="differs from the 0.01 s the controller was designed for"):
        simulate(plant, Zero(), ref, 0.1, dt=0.005)
    res = simulate(plant, Zero(), ref, 0.1)  # the period is the controller's
    assert res.meta["dt"] == 0.01 and len(res) == 10


def test_a_switched_plant_checks_its_parts():
    platform = sp.StewartPlatform.from_urdf()
    a, b = LinearPlant(platform), LinearPlant(platform)
    with pytest.raises(InputError, match="one time fewer"):
        SwitchedPlant([a, b], [])
    with pytest.raises(InputError, match="increase"):
        SwitchedPlant([a, b, a], [2.0, 1.0])
    s = SwitchedPlant([a, b, a], [1.0, 2.0])
    assert [s.index(t) for t in (0.0, 0.99, 1.0, 1.5, 2.0, 9.0)] == [0, 0, 1, 1, 2, 2]


def test_plants_of_the_registry_build_from_the_rig_and_apply_the_errors():
    rig = load_scenario("paper").rig
    platform = rig.platform(None)
    lin = default_plants.get("linear").from_rig(rig, platform, RigErrors(ksv_error=0.2, friction_scale=2.0))
    np.testing.assert_allclose(lin.actuator.K_sv, np.asarray(rig.actuator.K_sv) * 1.2, rtol=1e-15)
    np.testing.assert_allclose(lin.actuator.coulomb_friction, np.asarray(rig.actuator.coulomb_friction) * 2.0)
    hyd = default_plants.get("hydraulic").from_rig(rig, platform, RigErrors(ksv_error=0.2, friction_scale=2.0))
    assert hyd.hydraulics.rated_flow == pytest.approx(rig.hydraulics.rated_flow * 1.2, rel=1e-15)
    assert np.all(hyd.actuator.C_A == 0.0)  # the chambers replace Eq. 20's damping
    assert hyd.actuator.coulomb_velocity == rig.actuator.coulomb_velocity  # every other field kept
    with pytest.raises(InputError, match="cannot be built from a rig"):
        Plant.from_rig.__func__(sp.DecoupledLegPlant, rig, platform)


def test_controller_tables_of_a_scenario_round_trip_through_toml_and_bad_ones_are_refused(tmp_path):
    from stewart_pin.analysis.scenario import scenario_to_toml

    s = load_scenario("paper").replace(controller={"smc": {"sliding": {"c": 25.0, "K": 40.0, "Phi": 1.0}}})
    p = tmp_path / "s.toml"
    p.write_text(scenario_to_toml(s))
    back = load_scenario(p)
    assert back.controller == s.controller
    spec = registry().spec("smc")
    gains = spec.options_from_data(back.controller["smc"])["sliding"]
    assert (gains.c, gains.K, gains.Phi) == (25.0, 40.0, 1.0)
    assert spec.options_to_data({"sliding": gains}) == {"sliding": {"c": 25.0, "K": 40.0, "Phi": 1.0}}
    with pytest.raises(GainError, match="an option a scenario may set for smc: sliding"):
        spec.options_from_data({"fan": {}})
    with pytest.raises(GainError, match="fields of SlidingGains"):
        spec.options_from_data({"sliding": {"phi": 1.0}})
    with pytest.raises(GainError, match="Phi"):
        spec.options_from_data({"sliding": {"Phi": -1.0}})
    with pytest.raises(sp.StewartError, match="controller.nope: no such controller"):
        compare(s.replace(controller={"nope": {}}), ["smc"], workers=1)


def test_compiled_kernels_are_cached_in_the_user_cache_folder_not_beside_the_package(tmp_path):
    """An uninstall then leaves nothing behind; NUMBA_CACHE_DIR, when set, is numba's own rule."""
    env = {k: v for k, v in os.environ.items() if k != "NUMBA_CACHE_DIR"}
    env["STEWART_PIN_CACHE_DIR"] = str(tmp_path / "cache")
    code = "import stewart_pin.model.actuator as a, numpy as np; a.HydraulicActuator().friction(np.zeros(6))"
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stderr
    cached = list((tmp_path / "cache").rglob("*.nbi"))
    assert any("actuator" in p.name for p in cached), cached
    package = Path(sp.__file__).parent
    assert not list(package.rglob("*.nbi")), "a kernel index beside the package"
