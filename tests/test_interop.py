"""Interop: scipy.signal and python-control models of the nominal leg, pandas and xarray results, the CLI's help."""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import stewart_pin as sp
from stewart_pin.simulation.identification import zoh_model

ROOT = Path(__file__).resolve().parents[1]
NOMINAL = sp.NominalModel([141.7, 150.0, 160.0, 170.0, 180.0, 190.0], [6843.0, 7000.0, 7.8e4, 5e3, 1e4, 2e4], 2000.0)


@pytest.mark.parametrize("dt", [0.01, 0.002])
def test_scipy_and_control_models_equal_the_identification_zoh_model(dt):
    """The frequency responses equal the ZOH model the identification fits (closed form), to 1e-10."""
    from stewart_pin.model.nominal import python_control

    control = python_control()  # python-control, whatever folder the suite runs from
    w = 2 * np.pi * np.geomspace(0.2, 0.45 / dt, 40)  # below Nyquist
    for leg in range(6):
        M, C, K = (float(np.asarray(getattr(NOMINAL, k))[leg]) for k in ("M_TL", "C_TL", "K_sv"))
        want = zoh_model(M, C, K, w, dt)
        _, H = NOMINAL.to_lti(leg, dt).freqresp(w * dt)  # discrete systems take w in rad/sample
        assert np.abs(H - want).max() <= 1e-10 * np.abs(want).max()
        G = control.frequency_response(NOMINAL.to_control(leg, dt), w).complex
        assert np.abs(np.ravel(G) - want).max() <= 1e-10 * np.abs(want).max()
        # continuous: K / (M s^2 + C s) at s = jw
        s = 1j * w
        _, Hc = NOMINAL.to_lti(leg).freqresp(w)
        np.testing.assert_allclose(Hc, K / (M * s**2 + C * s), rtol=1e-12)
    assert len(NOMINAL.to_lti()) == 6 and NOMINAL.to_lti(2, dt).dt == dt
    with pytest.raises(sp.InputError, match="leg"):
        NOMINAL.to_lti(6)
    with pytest.raises(sp.InputError, match="dt"):
        NOMINAL.to_lti(0, -1.0)


def test_python_control_and_stewart_pin_control_live_in_one_process(tmp_path):
    # asked in a process of its own, away from the checkout (whose control/ folder is this package's)
    probe = subprocess.run([sys.executable, "-c", "import control"], capture_output=True, cwd=tmp_path, timeout=120)
    if probe.returncode != 0:
        pytest.skip("python-control is not installed")
    code = (
        "import control, stewart_pin.control, stewart_pin as sp;"
        "assert control.__name__ == 'control' and hasattr(control, 'tf');"
        "assert stewart_pin.control.SMCWithFAN.__module__ == 'stewart_pin.control.smc';"
        "g = sp.NominalModel(150.0, 7000.0, 2000.0).to_control(0, 0.01);"
        "print(isinstance(g, control.TransferFunction), g.dt)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=tmp_path, timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == ["True", "0.01"]


def test_a_missing_extra_is_named(monkeypatch):
    import importlib

    real = importlib.import_module

    def no_extras(name, *a, **k):
        if name in ("pandas", "control"):
            raise ImportError(f"No module named {name!r}")
        return real(name, *a, **k)

    monkeypatch.setattr(importlib, "import_module", no_extras)
    res = _result()
    with pytest.raises(sp.MissingExtraError, match=r"stewart-pin\[pandas\]"):
        res.to_dataframe()
    with pytest.raises(sp.MissingExtraError, match=r"stewart-pin\[control\]"):
        NOMINAL.to_control(0)


def _result():
    from stewart_pin.analysis.runs import run
    from stewart_pin.analysis.scenario import BUILTIN

    return run(BUILTIN["heave"].replace(duration=2.0), "smc-fan")


@pytest.fixture(scope="module")
def result():
    return _result()


def _same(a: sp.SimulationResult, b: sp.SimulationResult) -> None:
    for name in (
        "t",
        "q",
        "qd",
        "l",
        "ld",
        "l_measured",
        "q_ref",
        "l_ref",
        "ld_ref",
        "ldd_ref",
        "u",
        "u_applied",
        "psi",
    ):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)
    assert set(a.internals) == set(b.internals)
    for k in a.internals:
        np.testing.assert_array_equal(a.internals[k], b.internals[k], err_msg=k)
    np.testing.assert_array_equal(a.final_state, b.final_state)
    assert json.dumps(a.meta, sort_keys=True) == json.dumps(b.meta, sort_keys=True)


def test_dataframe_round_trip_keeps_every_array_and_the_metadata(result):
    pytest.importorskip("pandas")
    df = result.to_dataframe()
    assert df.index.name == "t" and df.shape[0] == len(result)
    assert list(df["q"].columns) == ["x", "y", "z", "roll", "pitch", "yaw"] and list(df["l"].columns) == list("123456")
    assert df.attrs["meta"]["controller"] == "smc-fan" and df.attrs["units"]["u"] == "V"
    np.testing.assert_array_equal(df[("l", "3")].to_numpy(), result.l[:, 2])
    _same(result, sp.SimulationResult.from_dataframe(df))


def test_xarray_round_trip_keeps_every_array_and_the_metadata(result, tmp_path):
    pytest.importorskip("xarray")
    ds = result.to_xarray()
    per_leg = [k for k, v in result.internals.items() if v.ndim == 2 and v.shape[1] == 6]
    assert per_leg and all(ds[f"internal_{k}"].dims == ("time", "leg") for k in per_leg)  # psi_a_hat by leg
    assert ds["q"].dims == ("time", "axis") and ds["l"].dims == ("time", "leg") and ds["l"].attrs["units"] == "m"
    assert ds.attrs["controller"] == "smc-fan" and float(ds.attrs["dt"]) == result.meta["dt"]
    assert float(ds["l"].sel(leg=3).isel(time=10)) == result.l[10, 2]
    _same(result, sp.SimulationResult.from_xarray(ds))


def test_csv_header_carries_the_metadata(result, tmp_path):
    path = result.to_csv(tmp_path / "r.csv")
    lines = path.read_text().splitlines()
    meta = json.loads(lines[1].removeprefix("# meta: "))
    assert lines[0].startswith("#") and meta["controller"] == "smc-fan" and meta["dt"] == result.meta["dt"]
    import csv

    rows = list(csv.reader(line for line in lines if not line.startswith("#")))
    col = rows[0].index("l_1")
    np.testing.assert_allclose([float(r[col]) for r in rows[1:]], result.l[:, 0], rtol=1e-15)


def test_identify_command_writes_the_model_the_bode_figure_and_json(tmp_path, capsys):
    from stewart_pin.analysis.cli import main

    out = tmp_path / "id"
    assert main(["identify", "--scenario", "heave", "--legs", "1", "--samples", "256", "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "M_TL [kg]" in text and "fit error" in text
    data = json.loads((out / "identification.json").read_text())
    assert len(data["nominal"]["M_TL"]) == 6 and data["meta"]["legs"] == [0]
    assert len(data["frf_real"][0]) == len(data["frequencies_hz"]) > 10
    assert (out / "identification_bode.png").stat().st_size > 20_000
    for bad in (["--legs", "7"], ["--legs", "x"], ["--samples", "3"]):
        assert main(["identify", "--scenario", "heave", "--out", str(out), *bad]) == 2


def _walk(parser: argparse.ArgumentParser, path: str = "stewart-pin"):
    yield path, parser
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for name, sub in action.choices.items():
                yield from _walk(sub, f"{path} {name}")


def test_every_option_of_every_command_has_help_and_its_default():
    from stewart_pin.analysis.cli import build_parser

    seen = 0
    for path, parser in _walk(build_parser()):
        for action in parser._actions:
            if isinstance(action, argparse._SubParsersAction) or not action.option_strings:
                continue
            assert action.help and action.help.strip(), f"{path} {action.option_strings} has no help"
            seen += 1
        text = parser.format_help()
        assert "``" not in text and ":class:" not in text  # plain text, not reStructuredText
        for action in parser._actions:
            if action.option_strings and action.default not in (None, False, argparse.SUPPRESS) and action.nargs != 0:
                shown = f"default: {action.default}" in " ".join(text.split()) or "default" in (action.help or "")
                assert shown, f"{path} {action.option_strings}: its default {action.default!r} is not shown"
    assert seen > 40
    # --controllers everywhere a command runs controllers, --controller kept as its alias
    for cmd in ("compare", "sweep", "animate", "view"):
        args = build_parser().parse_args(
            [cmd, "--controller", "smc", *(["--html", "x.html"] if cmd == "animate" else [])]
        )
        assert args.controllers == "smc"


def test_the_python_control_and_pandas_snippet_runs(tmp_path):
    text = (ROOT / "docs" / "interop.md").read_text(encoding="utf-8")
    start = text.index("## python-control, scipy, pandas, xarray")
    snippet = text[start:].split("```python\n", 1)[1].split("\n```", 1)[0]
    (tmp_path / "snippet.py").write_text(snippet)
    # as a user runs it: from their own folder, where `import control` is python-control
    out = subprocess.run([sys.executable, "snippet.py"], capture_output=True, text=True, cwd=tmp_path, timeout=300)
    assert out.returncode == 0, out.stderr[-2000:]
    assert "phase margin" in out.stdout
    assert "36 states; slowest oil column 236 rad/s" in out.stdout, out.stdout
