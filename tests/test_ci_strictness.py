"""Under any truthy CI a skipped test fails the run; locally it stays a skip."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

HERE = Path(__file__).resolve().parent


@pytest.mark.parametrize("ci, fails", [("1", True), ("true", True), ("yes", True), ("", False), ("0", False)])
def test_a_skip_fails_under_ci(tmp_path, ci, fails):
    shutil.copy(HERE / "conftest.py", tmp_path / "conftest.py")
    (tmp_path / "test_probe.py").write_text(
        "import pytest\n\ndef test_probe():\n    pytest.importorskip('a_module_that_does_not_exist')\n"
    )
    env = {k: v for k, v in os.environ.items() if k != "CI"}
    if ci:
        env["CI"] = ci
    out = subprocess.run(
        [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", str(tmp_path)],
        capture_output=True,
        text=True,
        env=env,
        cwd=tmp_path,
    )
    assert (out.returncode != 0) is fails, out.stdout
    if fails:
        assert "skipped under CI" in out.stdout
