"""The built wheel: import names, packaged data, and python-control left alone."""

from __future__ import annotations

import os
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]


def test_control_guard_refuses_the_bare_name():
    import importlib.util

    spec = importlib.util.spec_from_file_location("control", REPO / "control" / "__init__.py")
    module = importlib.util.module_from_spec(spec)
    with pytest.raises(ImportError, match="stewart_pin.control"):
        spec.loader.exec_module(module)


def test_importing_control_does_not_load_pinocchio():
    code = "import sys, stewart_pin.control; print('pinocchio' in sys.modules, 'numba' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd="/", timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == ["False", "False"]


@pytest.mark.slow
def test_wheel_in_a_fresh_venv(tmp_path):
    dist = tmp_path / "dist"
    subprocess.run(
        [sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w", str(dist), str(REPO)], check=True, timeout=600
    )
    (wheel,) = dist.glob("stewart_pin-*.whl")
    names = zipfile.ZipFile(wheel).namelist()
    tops = {n.split("/")[0] for n in names if not n.split("/")[0].endswith(".dist-info")}
    assert tops == {"stewart_pin"}, f"the wheel installs top-level {tops}"
    assert "stewart_pin/control/__init__.py" in names and "stewart_pin/analysis/cli.py" in names
    assert "stewart_pin/urdf/stewart_platform.urdf" in names and "stewart_pin/py.typed" in names
    # every module of the source tree is in the wheel (a subpackage left out of pyproject's list is not)
    mapping = {"stewart_pin": "stewart_pin", "control": "stewart_pin/control", "analysis": "stewart_pin/analysis"}
    for folder, inside in mapping.items():
        for src in (REPO / folder).rglob("*.py"):
            rel = src.relative_to(REPO / folder).as_posix()
            if "__pycache__" in rel or (folder == "stewart_pin" and rel.split("/")[0] in ("control", "analysis")):
                continue
            assert f"{inside}/{rel}" in names, f"{folder}/{rel} is not in the wheel"

    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True, timeout=300)
    py = venv / "bin" / "python"
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")}
    # the wheel alone, plus numpy (all stewart_pin.control needs): no Pinocchio in this venv
    subprocess.run(
        [str(py), "-m", "pip", "install", "-q", "--no-deps", str(wheel), "numpy"], check=True, env=env, timeout=600
    )
    probe = (
        "import importlib.util, sys, stewart_pin.control, stewart_pin;"
        "assert 'pinocchio' not in sys.modules;"
        "print(stewart_pin.control.__name__);"
        "s = importlib.util.find_spec('control');"
        "print('none' if s is None else s.origin)"
    )
    out = subprocess.run([str(py), "-c", probe], capture_output=True, text=True, cwd=tmp_path, env=env, timeout=120)
    assert out.returncode == 0, out.stderr
    name, origin = out.stdout.split()
    assert name == "stewart_pin.control" and origin == "none"  # the bare name resolves to nothing of ours

    # with python-control installed beside it, `control` is python-control's, untouched
    got = subprocess.run(
        [str(py), "-m", "pip", "install", "-q", "--no-deps", "control"],
        env=env,
        timeout=600,
        capture_output=True,
        text=True,
    )
    if got.returncode != 0:
        pytest.skip("python-control could not be installed here (no package index)")
    out = subprocess.run([str(py), "-c", probe], capture_output=True, text=True, cwd=tmp_path, env=env, timeout=120)
    assert out.returncode == 0, out.stderr
    name, origin = out.stdout.split()
    text = Path(origin).read_text()
    assert "stewart_pin" not in text and "python-control" in text.lower()


def test_the_readme_is_a_front_door_under_300_lines_with_both_commands_first():
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    text = (root / "README.md").read_text(encoding="utf-8")
    assert len(text.splitlines()) < 300
    first = text.index("## ")
    assert text[first:].startswith("## Set-up: the two commands")  # the commands before anything else
    assert "pip install . && stewart-pin compare" in text and 'pip install ".[test]" && pytest -n auto' in text
    assert (root / "CHANGELOG.md").is_file() and "CHANGELOG.md" in text
