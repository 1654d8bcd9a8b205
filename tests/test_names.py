"""Names that become file names: one rule (``analysis/names.py``), and nothing written outside the asked folder."""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from stewart_pin.analysis.names import safe_name

from stewart_pin.errors import InputError


@pytest.mark.parametrize("name", ["paper", "smc-fan", "roll_pitch.2", "a+b", "x" * 100])
def test_safe_names_are_used_as_given(name):
    assert safe_name(name) == name


@pytest.mark.parametrize(
    "name",
    ["../../x", "/abs/path", "a/b", "a\\b", "..", ".hidden", "", "x" * 101, "nul\x00", "tab\tname", "é", 3, None],
)
def test_names_that_could_leave_the_folder_are_refused_naming_what_they_are(name):
    with pytest.raises(InputError, match="scenario name"):
        safe_name(name, "scenario name")


@pytest.mark.parametrize("bad", ["/abs/escape", "../../escape"])
def test_a_scenario_name_that_would_escape_is_refused_before_any_run(tmp_path, capsys, monkeypatch, bad):
    from stewart_pin.analysis.cli import main

    work = tmp_path / "work"
    work.mkdir()
    toml = work / "s.toml"
    toml.write_text(f'name = "{bad}"\nduration = 2.0\n', encoding="utf-8")
    monkeypatch.chdir(work)
    assert main(["compare", "--scenario", str(toml), "--controllers", "pid", "--no-progress"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "cannot be used in a file name" in err[0], err
    assert sorted(p.name for p in tmp_path.rglob("*")) == ["s.toml", "work"]  # nothing written anywhere
    assert not Path("/abs/escape").exists()


def _alive(pid: str) -> bool:
    stat = Path(f"/proc/{pid}/stat")
    try:
        return stat.read_text().split()[2] != "Z"
    except FileNotFoundError:
        return False


@pytest.mark.slow
def test_a_killed_sweep_leaves_no_pool_worker_running(tmp_path):
    """``kill -9`` of a sweep: its workers, which the kernel re-parents, are gone within 5 s (PR_SET_PDEATHSIG)."""
    exe = shutil.which("stewart-pin") or str(Path(sys.executable).parent / "stewart-pin")
    cli = subprocess.Popen(
        [
            exe,
            "sweep",
            "--scenario",
            "heave",
            "--param",
            "payload_mass=100,200,300,400,500,600",
            "--controllers",
            "smc",
            "--workers",
            "2",
            "--no-progress",
            "--out",
            str(tmp_path / "s"),
        ],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        cwd=tmp_path,
    )
    deadline = time.monotonic() + 60.0
    children: list[str] = []
    while time.monotonic() < deadline and len(children) < 2:  # the pool has started its two workers
        children = Path(f"/proc/{cli.pid}/task/{cli.pid}/children").read_text().split()
        time.sleep(0.05)
    assert len(children) >= 2, f"the sweep's pool did not start: {children}"
    cli.send_signal(signal.SIGKILL)
    cli.wait(timeout=10)
    deadline = time.monotonic() + 5.0
    alive = set(children)
    while alive and time.monotonic() < deadline:
        alive = {p for p in alive if _alive(p)}
        time.sleep(0.1)
    for p in alive:
        os.kill(int(p), signal.SIGKILL)
    assert not alive, f"pool workers left running 5 s after kill -9 of the sweep: {alive}"
