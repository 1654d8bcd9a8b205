"""Hardening, second round: every output through the one writer, every input through the one reader, bounds before work.

One test per class of failure, each over inputs of its own: symbolic links planted at output
names, special and oversize files at every reader, MJCF held to the URDF's rules, numbers that
would overflow the checks, unbounded requests, late errors made early, a run that fails in its
first interval, placeholders in names that reach a page, records and manifests tampered with,
and the command line's and the API's edges.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np
import pytest
from stewart_pin.analysis.cli import main
from stewart_pin.analysis.compare import compare
from stewart_pin.analysis.page import substitute
from stewart_pin.analysis.scenario import BUILTIN, ScenarioError, load_scenario
from stewart_pin.analysis.sweep import MAX_RUNS, monte_carlo_runs, sweep, sweep_runs
from stewart_pin.analysis.tune import load_gains
from stewart_pin.control import CallOrderError, GainError, default_registry
from stewart_pin.control.model import LegLimits

import stewart_pin as sp
from stewart_pin.errors import InputError
from stewart_pin.files import LIMITS, read_bounded
from stewart_pin.model.mjcf_writer import write_mjcf
from stewart_pin.simulation.results import SimulationResult

SHORT = 'name = "short"\nduration = 1.0\ntransient = 0.5\n[motion]\nz = [{amplitude = 0.02, frequency = 0.5}]\n'


@pytest.fixture()
def short(tmp_path):
    f = tmp_path / "short.toml"
    f.write_text(SHORT, encoding="utf-8")
    return f


def _plant_links(folder: Path, names: list[str], victim: Path) -> None:
    folder.mkdir(parents=True, exist_ok=True)
    for n in names:
        os.symlink(victim, folder / n)


# ------------------------------------------------------------------ outputs never follow a planted link
def test_no_command_writes_through_a_symbolic_link_planted_at_an_output_name(tmp_path, short):
    victim = tmp_path / "victim.txt"
    victim.write_text("keep me", encoding="utf-8")
    cmp_out = tmp_path / "cmp"
    names = ["comparison.json", "report.md", "report.html", "manifest.json", "run-smc.npz", "tracking_errors.png"]
    _plant_links(cmp_out, names, victim)
    argv = ["compare", "--scenario", str(short), "--controllers", "smc", "--out", str(cmp_out), "--no-progress"]
    assert main([*argv, "--json", str(cmp_out / "extra.json")]) == 0
    sw_out = tmp_path / "sw"
    _plant_links(sw_out, ["summary.csv", "summary.json", "sweep_payload_mass.png"], victim)
    assert (
        main(["sweep", "--scenario", str(short), "--controllers", "smc", "--param", "payload_mass=200,300",
              "--out", str(sw_out), "--workers", "1", "--no-progress"]) == 0
    )  # fmt: skip
    html = tmp_path / "page.html"
    os.symlink(victim, html)
    assert main(["animate", "--scenario", str(short), "--controller", "smc", "--html", str(html), "--no-progress"]) == 0
    tuned = tmp_path / "tuned.toml"
    os.symlink(victim, tuned)
    assert main(["tune", "--controllers", "pid", "--train", str(short), "--test", "", "--trials", "2",
                 "--out", str(tuned), "--no-progress"]) == 0  # fmt: skip
    dec = tmp_path / "dec.json"
    os.symlink(victim, dec)
    assert main(["decompose", "--samples", "2", "--scenario", str(short), "--json", str(dec)]) == 0
    assert victim.read_text(encoding="utf-8") == "keep me"  # nothing written through any of them
    for p in [*(cmp_out / n for n in names), *(sw_out / n for n in ("summary.csv", "summary.json")), html, tuned, dec]:
        assert p.is_file() and not p.is_symlink(), p  # the name itself was replaced
    runs = tmp_path / "sw2"
    runs.mkdir()
    os.symlink(tmp_path, runs / "runs")  # a planted folder: the records would land outside
    with pytest.raises(InputError, match="symbolic link"):
        sweep(sweep_runs(load_scenario(short), {"payload_mass": [250.0]}, ["smc"]), runs, workers=1)


# ------------------------------------------------------------------ only regular files of bounded size are read
@pytest.mark.parametrize("kind", sorted(LIMITS))
def test_every_reader_refuses_fifos_devices_folders_and_oversize_files(tmp_path, kind):
    fifo = tmp_path / "fifo"
    os.mkfifo(fifo)  # opened without blocking: a FIFO with no writer must not hang the reader
    big = tmp_path / "big"
    with open(big, "wb") as fh:  # sparse: no disk used
        fh.truncate(LIMITS[kind] + 1)
    for path, why in ((fifo, "a FIFO"), (Path("/dev/zero"), "a device"), (tmp_path, "a folder"), (big, "bytes")):
        with pytest.raises(InputError, match=why):
            read_bounded(path, kind)


def test_each_command_refuses_a_special_file_in_one_line(tmp_path, capsys):
    fifo = tmp_path / "in.fifo"
    os.mkfifo(fifo)
    for argv in (
        ["compare", "--scenario", str(fifo)],
        ["info", "--urdf", str(fifo)],
        ["info", "--mjcf", str(fifo)],
        ["compare", "--gains", str(fifo)],
        ["info", "--urdf", "/dev/zero"],
    ):
        assert main(argv) == 2, argv
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and ("FIFO" in err or "device" in err), (argv, err)
    with pytest.raises(InputError, match="FIFO"):
        SimulationResult.load(fifo)
    with pytest.raises(ScenarioError, match="FIFO"):
        load_gains(fifo)


def test_deep_and_huge_descriptions_are_refused_before_any_parser(tmp_path):
    deep = tmp_path / "deep.xml"
    body = "".join(f'<body name="b{i}">' for i in range(100)) + "</body>" * 100
    deep.write_text(f"<mujoco><worldbody>{body}</worldbody></mujoco>", encoding="utf-8")
    with pytest.raises(sp.URDFError, match="nested more than|links or bodies"):
        sp.StewartPlatform.from_mjcf(deep)
    many = tmp_path / "many.urdf"
    links = "".join(f'<link name="l{i}"/>' for i in range(1500))
    many.write_text(f'<robot name="r">{links}</robot>', encoding="utf-8")
    with pytest.raises(sp.URDFError, match="1500 links"):
        sp.StewartPlatform.from_urdf(many)


# ------------------------------------------------------------------ MJCF held to the URDF's rules
@pytest.fixture(scope="module")
def reference_mjcf(tmp_path_factory):
    path = tmp_path_factory.mktemp("mjcf") / "reference.xml"
    write_mjcf(path)
    return path


@pytest.mark.parametrize(
    ("old", "new", "message"),
    [
        ('mass="0.5"', 'mass="-0.5"', "mass or inertia is >= 0"),
        ('fullinertia="', 'fullinertia="-', "mass or inertia is >= 0"),
        ("<worldbody>", '<include file="other.xml"/><worldbody>', "include"),
        ("<connect ", '<weld body1="base" body2="platform"/><connect ', "weld"),
        ("<connect ", '<joint joint1="leg1_ux"/><connect ', "<joint> equality"),
        ('anchor="', 'anchor="nan ', "not finite"),
        ('name="platform"', 'name="plat&quot;form"', "letters, digits"),
        ('pos="', 'pos="1e999 ', "not finite"),
    ],
)
def test_mjcf_input_passes_the_urdfs_rules_or_is_refused_by_name(reference_mjcf, tmp_path, old, new, message):
    text = reference_mjcf.read_text(encoding="utf-8")
    assert old in text
    bad = tmp_path / "bad.xml"
    bad.write_text(text.replace(old, new, 1), encoding="utf-8")
    with pytest.raises(sp.URDFError, match=message):
        sp.StewartPlatform.from_mjcf(bad)


# ------------------------------------------------------------------ numbers that would overflow a check
@pytest.mark.parametrize("value", ["1e308", "1e12", "-1e308"])
def test_overflowing_inertias_and_masses_are_refused(tmp_path, value):
    text = sp.model.urdf_writer.generate_urdf(sp.StewartGeometry())
    bad = tmp_path / "bad.urdf"
    bad.write_text(text.replace('ixx="', f'ixx="{value}" old_ixx="', 1), encoding="utf-8")
    with pytest.raises(sp.URDFError, match="inertia"):
        sp.StewartPlatform.from_urdf(bad)
    bad.write_text(text.replace('<mass value="', f'<mass value="{value.lstrip("-")}" old="', 1), encoding="utf-8")
    with pytest.raises(sp.URDFError, match="mass"):
        sp.StewartPlatform.from_urdf(bad)
    for field in ("payload_mass", "platform_mass", "rod_mass"):
        with pytest.raises(sp.ParameterError, match=field):
            sp.StewartGeometry(**{field: abs(float(value))})


# ------------------------------------------------------------------ every unbounded request refused before work
def test_unbounded_requests_are_refused_before_any_work(capsys, short):
    s = load_scenario(short)
    with pytest.raises(InputError, match=str(MAX_RUNS)):
        sweep_runs(s, {"payload_mass": list(range(1000)), "ksv_error": [0.01 * i for i in range(1000)]}, ["smc"])
    with pytest.raises(InputError, match="at most"):
        monte_carlo_runs(s, {"payload_mass": (200.0, 300.0)}, ["smc"], 10**9)
    with pytest.raises(InputError, match="samples"):
        from stewart_pin.simulation import simulate

        plant, ref = _plant_and_ref()
        simulate(plant, default_registry.create("pid", _Nom(), 0.01, limits=_LIM), ref, 1e9, dt=0.01)
    for argv, what in (
        (["decompose", "--samples", "1000000000"], "at most 10000"),
        (["compare", "--workers", "100000"], "at most"),
        (["sweep", "--workers", "100000"], "at most"),
        (["animate", "--scenario", str(short), "--fps", "240", "--html", str(short.with_suffix(".html"))], None),
        (["tune", "--trials", "100000000"], "at most"),
    ):
        code = main(argv)
        err = capsys.readouterr().err
        if what is None:
            assert code == 0  # 1 s at 240 fps is 241 frames: within the limit
        else:
            assert code == 2 and what in err, (argv, err)


def test_an_animation_of_too_many_frames_is_refused_before_the_run(tmp_path, capsys):
    long = tmp_path / "long.toml"
    long.write_text('name = "long"\nduration = 1000.0\n', encoding="utf-8")
    assert main(["animate", "--scenario", str(long), "--fps", "240", "--html", str(tmp_path / "x.html")]) == 2
    assert "frames" in capsys.readouterr().err  # refused at once: a 1000 s run was never simulated


# ------------------------------------------------------------------ late errors made early
def test_outputs_that_cannot_be_written_are_refused_before_any_run(tmp_path, capsys, short):
    folder = tmp_path / "a-folder"
    folder.mkdir()
    afile = tmp_path / "a-file"
    afile.write_text("x")
    for argv in (
        ["compare", "--scenario", str(short), "--json", str(folder)],
        ["compare", "--scenario", str(short), "--out", str(afile)],
        ["compare", "--scenario", str(short), "--out", "/proc/stewart-pin-out"],
        ["animate", "--scenario", str(short), "--html", str(folder)],
        ["decompose", "--json", str(folder)],
        ["info", "--json", str(folder)],
        ["sweep", "--scenario", str(short), "--param", "payload_mass=250", "--out", str(afile)],
        ["urdf", "--out", str(folder)],
    ):
        assert main(argv) == 2, argv
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and "Traceback" not in err, (argv, err)


# ------------------------------------------------------------------ a run that fails in its first interval
class _FailsAtOnce:
    dt = 0.01

    def __init__(self, nominal, dt=0.01, *, limits):
        self.dt = dt

    def reset(self, t, lengths):
        pass

    def step(self, t, lengths, reference):
        raise RuntimeError("broken from the start")


@pytest.mark.parametrize("animation", [True, False])
def test_a_run_that_fails_in_its_first_interval_is_a_result_like_any_failure(tmp_path, animation):
    default_registry.register("fails-at-once", _FailsAtOnce, "a test's", replace=True)
    try:
        s = BUILTIN["heave"].replace(duration=1.0, transient=0.5)
        comp = compare(s, ["fails-at-once", "smc"], out=tmp_path, animation=animation, workers=1)
    finally:
        default_registry.unregister("fails-at-once")
    assert comp.metrics["fails-at-once"]["status"] == "failed"
    assert comp.metrics["smc"]["status"] == "completed"
    manifest = json.loads((tmp_path / "manifest.json").read_text())
    assert "report.html" in manifest["files"] and "run-fails-at-once.npz" in manifest["files"]


# ------------------------------------------------------------------ placeholders in names
@pytest.mark.parametrize("name", ["__TRACKS__", "__DATA__", "__OVERLAY__"])
def test_a_name_holding_a_placeholder_is_not_substituted_again(name):
    template = "var DATA = __DATA__; var OV = __OVERLAY__; var T = __TRACKS__;"
    out = substitute(template, {"__DATA__": f'["{name}"]', "__OVERLAY__": f'{{"n": "{name}"}}', "__TRACKS__": "[]"})
    assert out == f'var DATA = ["{name}"]; var OV = {{"n": "{name}"}}; var T = [];'


def test_a_controller_named_like_a_placeholder_gets_a_working_page(tmp_path):
    spec = default_registry.spec("smc")
    default_registry.register("__TRACKS__", spec.factory, "smc under a hostile name", sliding=True, replace=True)
    try:
        compare(BUILTIN["heave"].replace(duration=1.0, transient=0.5), ["__TRACKS__"], out=tmp_path, animation=True,
                workers=1)  # fmt: skip
    finally:
        default_registry.unregister("__TRACKS__")
    page = (tmp_path / "report.html").read_text(encoding="utf-8")
    assert "var animations = [" in page or "__TRACKS__.map" not in page
    assert page.count('"__TRACKS__"') >= 1  # the name is data, substituted nowhere


# ------------------------------------------------------------------ records and manifests tampered with
def test_tampered_records_are_quarantined_each_copy_kept(tmp_path, short):
    s = load_scenario(short)
    runs = sweep_runs(s, {"payload_mass": [250.0]}, ["smc"])
    sweep(runs, tmp_path, workers=1, summary=False)
    record = tmp_path / "runs" / f"{runs[0].key}.json"
    for bad in ("{not json", json.dumps({"key": runs[0].key, "controller": "smc", "params": [1], "status": "x"})):
        record.write_text(bad, encoding="utf-8")
        res = sweep(runs, tmp_path, workers=1, summary=False)
        assert len(res.quarantined) == 1
    kept = sorted(p.name for p in (tmp_path / "runs").glob("*.corrupt*"))
    # the second corruption did not overwrite the first's copy: it is numbered from 1
    assert kept == [f"{runs[0].key}.json.corrupt", f"{runs[0].key}.json.corrupt.1"]
    record.write_text("{again", encoding="utf-8")
    sweep(runs, tmp_path, workers=1, summary=False)
    assert f"{runs[0].key}.json.corrupt.2" in {p.name for p in (tmp_path / "runs").glob("*.corrupt*")}


def test_an_edited_manifest_deletes_no_file_the_comparison_did_not_write(tmp_path):
    s = BUILTIN["heave"].replace(duration=1.0, transient=0.5)
    compare(s, ["smc"], out=tmp_path, workers=1)
    mine = tmp_path / "my-notes.txt"
    mine.write_text("mine", encoding="utf-8")
    m = json.loads((tmp_path / "manifest.json").read_text())
    m["files"]["my-notes.txt"] = {"key": "x", "bytes": 4, "sha256": "0" * 64}
    (tmp_path / "manifest.json").write_text(json.dumps(m), encoding="utf-8")
    compare(s, ["pid"], out=tmp_path, workers=1)
    assert mine.read_text() == "mine"  # its content is not what a comparison wrote: kept
    assert not (tmp_path / "run-smc.npz").exists()  # the previous comparison's own run: replaced


# ------------------------------------------------------------------ the command line's and the API's edges
def test_cli_and_api_edges(tmp_path, capsys, short):
    assert main(["compare", "--controllers", "", "--scenario", str(short)]) == 2
    assert "empty name" in capsys.readouterr().err
    assert main(["sweep", "--param", "payload_mass=200", "--param", "payload_mass=300"]) == 2
    assert "twice" in capsys.readouterr().err
    for name in ("smc-fan", "smc-fan-paper", "smc-eso", "smc-spo", "smc-eso-fan", "smc-fan-no-network"):
        ctrl = default_registry.create(name, _Nom(), 0.01, limits=_LIM)
        with pytest.raises(CallOrderError, match="before reset"):
            ctrl.step(0.0, np.full(6, 1.4), _Ref())
    with pytest.raises(GainError, match="an option of smc"):
        default_registry.create("smc", _Nom(), 0.01, limits=_LIM, colour="red")
    garbage = tmp_path / "garbage.npz"
    garbage.write_bytes(b"PK\x03\x04 not a zip at all")
    with pytest.raises(InputError, match="not a run"):
        SimulationResult.load(garbage)
    res = compare(BUILTIN["heave"].replace(duration=1.0, transient=0.5), ["smc"], workers=1).results["smc"]
    good = tmp_path / "good.npz"
    res.save(good)
    with np.load(good) as z:
        arrays = {k: z[k] for k in z.files}
    arrays["t"] = arrays["t"][:-3]
    np.savez(tmp_path / "short.npz", **arrays)
    with pytest.raises(InputError, match="rows, t has"):
        SimulationResult.load(tmp_path / "short.npz")


class _Nom:
    M_TL = np.full(6, 280.0)
    C_TL = np.full(6, 4500.0)
    K_sv = np.full(6, 2000.0)


class _Ref:
    l = np.full(6, 1.4)  # noqa: E741
    ld = np.zeros(6)
    ldd = np.zeros(6)


_LIM = LegLimits(u_max=10.0, stroke_centre=1.4, stroke_half=0.2)


def _plant_and_ref():
    from stewart_pin.simulation.plants import LinearPlant
    from stewart_pin.simulation.trajectory import Sine, SumOfSines

    platform = sp.StewartPlatform.from_urdf()
    return LinearPlant(platform, sp.HydraulicActuator()), SumOfSines(
        tuple(platform.home_pose), {"z": (Sine(0.02, 0.5),)}, 0.5
    )


# ------------------------------------------------------------------ late failures: one line, the right status, nothing half-written
def _cli(args, **kw):
    import subprocess
    import sys

    kw.setdefault(
        "cwd", Path(__file__).resolve().parent
    )  # not the checkout's root: its stewart_pin/ would shadow the install
    return subprocess.Popen(
        [sys.executable, "-m", "stewart_pin", *args], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, **kw
    )


def test_a_file_size_limit_mid_run_is_one_line_with_status_2(tmp_path, short):
    import resource

    def limit():
        resource.setrlimit(resource.RLIMIT_FSIZE, (20_000, 20_000))  # the runs' .npz are larger

    proc = _cli(["compare", "--scenario", str(short), "--controllers", "smc", "--out", str(tmp_path / "o"),
                 "--no-progress", "--no-animation"], preexec_fn=limit)  # fmt: skip
    _, err = proc.communicate(timeout=300)
    assert proc.returncode == 2 and err.strip().count("\n") == 0 and "cannot write" in err, err
    assert not list((tmp_path / "o").glob(".*.*"))  # no temporary left behind


def test_a_write_failing_mid_comparison_leaves_the_previous_comparison_whole(tmp_path, short):
    """A full disk (here a file-size limit) while the new set is written: the old set stays, byte for byte, unmixed."""
    import hashlib
    import resource

    out = tmp_path / "o"
    first = _cli(["compare", "--scenario", str(short), "--controllers", "pid", "--out", str(out), "--no-progress",
                  "--no-animation"])  # fmt: skip
    _, err = first.communicate(timeout=300)
    assert first.returncode == 0, err
    before = {p.name: hashlib.sha256(p.read_bytes()).hexdigest() for p in out.iterdir()}
    manifest = json.loads((out / "manifest.json").read_text())["files"]
    assert {n: e["sha256"] for n, e in manifest.items()} == {n: h for n, h in before.items() if n != "manifest.json"}

    def limit():
        resource.setrlimit(resource.RLIMIT_FSIZE, (60_000, 60_000))  # the first figures fit; a run's .npz does not

    second = _cli(["compare", "--scenario", str(short), "--controllers", "smc", "--out", str(out), "--no-progress",
                   "--no-animation"], preexec_fn=limit)  # fmt: skip
    _, err = second.communicate(timeout=300)
    assert second.returncode == 2 and "cannot write" in err, err
    after = {p.name: hashlib.sha256(p.read_bytes()).hexdigest() for p in out.iterdir()}
    assert after == before  # no new figure beside the old report, no staging folder, no temporary


def test_ctrl_c_is_status_130_and_keeps_what_was_written(tmp_path):
    import signal
    import time

    out = tmp_path / "sw"
    proc = _cli(["sweep", "--scenario", "heave", "--controllers", "smc", "--param", "payload_mass=200,250,300,350",
                 "--out", str(out), "--workers", "1", "--no-progress"])  # fmt: skip
    deadline = time.time() + 240
    while time.time() < deadline and not list((out / "runs").glob("*.json")):
        time.sleep(0.2)  # until the first record is written
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err
    assert "interrupted" in err and "Traceback" not in err
    for rec in (out / "runs").glob("*.json"):
        json.loads(rec.read_text())  # every record written is whole


def test_the_limits_are_the_documented_ones_and_a_file_at_the_limit_is_read_whole(tmp_path):
    mib = 1024 * 1024
    assert LIMITS == {
        "scenario": mib,
        "gains": mib,
        "urdf": 16 * mib,
        "mjcf": 16 * mib,
        "record": 16 * mib,
        "run": 2048 * mib,
    }  # fmt: skip  (docs/failures.md states them)
    exact = tmp_path / "exact"
    exact.write_bytes(b"x" * LIMITS["scenario"])
    assert read_bounded(exact, "scenario") == b"x" * LIMITS["scenario"]  # at the limit: read
    several = tmp_path / "several"
    data = bytes(range(256)) * (3 * mib // 256 + 7)  # more than one read's chunk
    several.write_bytes(data)
    assert read_bounded(several, "urdf") == data
    with pytest.raises(InputError, match="kind"):
        read_bounded(several, "picture")


@pytest.mark.parametrize("kind", ["scenario", "urdf"])
def test_a_file_that_grows_while_it_is_read_costs_one_byte_past_the_limit_in_reads_of_at_most_a_mebibyte(
    tmp_path, monkeypatch, kind
):
    """A file that never ends (appended to as it is read) is refused after ``limit + 1`` bytes, never more,
    asked for in reads of at most 1 MiB: what a reader holds is bounded by the limit, whatever the file does."""
    import stewart_pin.files as files

    path = tmp_path / "growing"
    path.write_bytes(b"x" * 10)
    asked = []

    def endless(fd, n):
        asked.append(n)
        return b"y" * n

    monkeypatch.setattr(files.os, "read", endless)
    with pytest.raises(InputError, match=f"grew past {LIMITS[kind]} bytes while it was read"):
        read_bounded(path, kind)
    assert sum(asked) == LIMITS[kind] + 1 and max(asked) <= 1024 * 1024, asked


@pytest.mark.parametrize(("field", "value"), [("K_sv", 1e308), ("C_A", 1e13), ("coulomb_friction", -1e308),
                                              ("u_max", 1e308), ("coulomb_velocity", 1e300), ("M_A", float("inf"))])  # fmt: skip
def test_overflowing_actuator_fields_are_refused_by_name(field, value):
    with pytest.raises(sp.ParameterError, match=field):
        sp.HydraulicActuator(**{field: value})


def test_a_staged_folder_moves_in_whole_replaces_planted_links_and_leaves_nothing_on_error(tmp_path, monkeypatch):
    from stewart_pin.atomic import STAGING_PREFIX, clean_staging, staged_folder

    outside = tmp_path / "outside.txt"
    outside.write_text("keep")
    dest = tmp_path / "d"
    dest.mkdir()
    (dest / "a.txt").symlink_to(outside)  # planted at an output name
    (dest / "old.txt").write_text("old")
    with pytest.raises(RuntimeError), staged_folder(dest) as stage:
        (stage / "a.txt").write_text("new")
        raise RuntimeError("the disk filled")
    assert sorted(p.name for p in dest.iterdir()) == ["a.txt", "old.txt"] and (dest / "a.txt").is_symlink()
    order = []
    real_replace = os.replace

    def spy(src, dst):  # noqa: ANN001
        order.append(Path(dst).name)
        real_replace(src, dst)

    with staged_folder(dest, last=("manifest.json",)) as stage:
        for name in ("manifest.json", "a.txt", "z.txt"):
            (stage / name).write_text(name)
        monkeypatch.setattr(os, "replace", spy)
    monkeypatch.undo()
    assert order == ["a.txt", "z.txt", "manifest.json"]  # the manifest after every file it vouches for
    assert not (dest / "a.txt").is_symlink() and (dest / "a.txt").read_text() == "a.txt"
    assert outside.read_text() == "keep"  # the link was replaced, not followed
    assert not list(dest.glob(f"{STAGING_PREFIX}*"))
    (dest / f"{STAGING_PREFIX}killed").mkdir()  # what a killed comparison leaves
    (dest / f"{STAGING_PREFIX}killed" / "x.png").write_bytes(b"x")
    assert [p.name for p in clean_staging(dest)] == [f"{STAGING_PREFIX}killed"]
    assert sorted(p.name for p in dest.iterdir()) == ["a.txt", "manifest.json", "old.txt", "z.txt"]
