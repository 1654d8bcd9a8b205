"""The benchmark scripts run (quick mode): timing figures live there, never in tests."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

BENCH = Path(__file__).resolve().parents[1] / "benchmarks"


@pytest.mark.parametrize(
    "script",
    [
        "bench_kinematics.py",
        "bench_dynamics.py",
        "bench_simulation.py",
        "bench_control.py",
        "bench_animation.py",
        "bench_sweep.py",
        "bench_main_job.py",
        "bench_batch.py",
        "bench_vs_mujoco.py",
        "study_engines.py",
    ],
)
def test_benchmark_runs_in_quick_mode(script):
    out = subprocess.run([sys.executable, str(BENCH / script), "--quick"], capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stderr
    assert "ratio" in out.stdout or "real time" in out.stdout, out.stdout


def test_the_sweep_benchmark_compares_with_another_checkout_in_pairs():
    """``--against`` alternates fresh processes of two installations (here this one twice) and prints their ratio."""
    cmd = [sys.executable, str(BENCH / "bench_sweep.py"), "--quick", "--pairs", "1"]
    cmd += ["--against", sys.executable, "--against-controller", "smc-fan-paper"]
    out = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stderr
    assert "pair 1:" in out.stdout and "median ratio over 1 pairs" in out.stdout, out.stdout


def test_the_documents_performance_figures_are_the_records_rendered():
    """docs/performance.md and the README's main-job sentence hold what benchmarks/records.py renders, nothing typed."""
    sys.path.insert(0, str(BENCH))
    import records

    rendered = records.render(records.load())
    from _blocks import blocks

    held = {}
    for doc in records.DOCUMENTS:
        held.update(blocks(doc.read_text(encoding="utf-8"), "records"))
    assert set(held) == set(rendered)
    for name, text in rendered.items():
        assert held[name] == text.strip("\n"), f"{name}: run python benchmarks/records.py --render"


def test_the_mutation_table_of_docs_testing_is_the_records_rendered():
    sys.path.insert(0, str(BENCH))
    import mutation
    from _blocks import blocks

    held = blocks(mutation.TESTING.read_text(encoding="utf-8"), "mutation")
    assert held["table"] == mutation.render_table(), "run python benchmarks/mutation.py --render"


@pytest.mark.parametrize(
    "script", sorted(p.name for p in BENCH.glob("*.py") if not p.name.startswith("_")) + ["../tests/anchors.py"]
)
def test_every_script_named_in_the_documents_answers_on_its_command_line(script):
    """``--help`` prints its usage: a script whose entry point went missing would do nothing, silently, and exit 0."""
    out = subprocess.run([sys.executable, str(BENCH / script), "--help"], capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    assert "usage:" in out.stdout.lower(), f"{script} --help printed nothing: is its __main__ entry point there?"
