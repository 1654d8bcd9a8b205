"""Heavy dependencies are imported at their first use (stewart_pin.lazy), and only then."""

from __future__ import annotations

import subprocess
import sys

import pytest

from stewart_pin.lazy import lazy_module


@pytest.fixture()
def package(tmp_path, monkeypatch):
    """A package ``lazyprobe`` whose modules count their executions in ``lazyprobe.RUNS``."""
    root = tmp_path / "lazyprobe"
    root.mkdir()
    (root / "__init__.py").write_text("RUNS = []\n")
    (root / "heavy.py").write_text("import lazyprobe\nlazyprobe.RUNS.append('heavy')\nVALUE = 42\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    yield "lazyprobe"
    for name in [n for n in sys.modules if n == "lazyprobe" or n.startswith("lazyprobe.")]:
        del sys.modules[name]


def test_the_module_runs_at_its_first_attribute_read_and_once(package):
    heavy = lazy_module(f"{package}.heavy")
    probe = sys.modules[package]  # finding a submodule imports its package
    assert probe.RUNS == [] and f"{package}.heavy" not in sys.modules  # named, not run
    assert "not imported yet" in repr(heavy)
    assert heavy.VALUE == 42 and probe.RUNS == ["heavy"]
    assert heavy.VALUE == 42 and probe.RUNS == ["heavy"]  # not run again
    real = sys.modules[f"{package}.heavy"]
    assert probe.heavy is real and "VALUE" in dir(heavy) and "(imported)" in repr(heavy)
    assert lazy_module(f"{package}.heavy") is real  # once imported, the real module itself


def test_threads_reading_a_deferred_module_at_once_run_it_once(package):
    import threading

    heavy = lazy_module(f"{package}.heavy")
    start = threading.Barrier(8)
    got = []

    def read():
        start.wait()
        got.append(heavy.VALUE)

    threads = [threading.Thread(target=read) for _ in range(8)]
    for th in threads:
        th.start()
    for th in threads:
        th.join()
    assert got == [42] * 8 and sys.modules[package].RUNS == ["heavy"]  # Python's import lock: one execution


def test_a_module_imported_already_is_returned_as_it_is(package):
    import importlib

    real = importlib.import_module(f"{package}.heavy")
    assert lazy_module(f"{package}.heavy") is real and type(real).__name__ == "module"


def test_a_module_that_is_not_installed_is_an_import_error_at_once(package):
    with pytest.raises(ImportError, match="nothing_here"):
        lazy_module(f"{package}.nothing_here")
    with pytest.raises(ImportError, match="stewart_pin_no_such_module"):
        lazy_module("stewart_pin_no_such_module")
    with pytest.raises(ImportError, match="stewart_pin_no_such_package.sub"):
        lazy_module("stewart_pin_no_such_package.sub")  # its package missing: the same error
    assert f"{package}.nothing_here" not in sys.modules


#: What the command line's import no longer executes (about a second of a two-second import).
DEFERRED = (
    "scipy.signal",
    "scipy.stats",
    "scipy.integrate",
    "scipy.interpolate",
    "scipy.optimize",
    "trimesh",
    "yourdfpy",
)

_PROBE = """
import sys
import stewart_pin.analysis.cli
import stewart_pin.model.nominal
print(sorted(n for n in {names!r} if n in sys.modules))
print(sorted(n for n in ("scipy.stats._stats_py", "trimesh.base", "scipy.signal._signaltools") if n in sys.modules))
from stewart_pin import NominalModel
print(type(NominalModel(100.0, 1000.0, 1.0).to_lti(0, dt=0.01)).__name__)
print("scipy.signal" in sys.modules)
"""


@pytest.mark.slow  # a fresh interpreter importing the command line: a few seconds, outside the quick tier
def test_importing_the_command_line_executes_none_of_the_deferred_modules_and_a_use_does(tmp_path):
    # from a folder of its own: from the checkout's root, ``-c`` would import its source folders, not the install
    out = subprocess.run(
        [sys.executable, "-c", _PROBE.format(names=DEFERRED)], capture_output=True, text=True, timeout=300, cwd=tmp_path
    )
    assert out.returncode == 0, out.stderr
    executed, inner, tf, after = out.stdout.strip().splitlines()
    assert executed == "[]" and inner == "[]", out.stdout
    assert tf == "TransferFunctionDiscrete" and after == "True"  # the first use imports it, and it works
