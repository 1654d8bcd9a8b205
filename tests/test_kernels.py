"""The compiled kernels: every one is listed for the first-run check, and the warm-up loads every one a run uses.

A kernel missing from :data:`stewart_pin.kernels.KERNELS` escapes the "compiling numerical
kernels" message; one that :func:`stewart_pin.kernels.warm_up` does not call is compiled (or
loaded from the cache) by every forked worker of a comparison instead of once before the fork.
"""

from __future__ import annotations

import importlib
import os
import pkgutil
import subprocess
import sys

import numba.core.registry

import stewart_pin
from stewart_pin.jit import stack_matrix, stack_vector
from stewart_pin.kernels import KERNELS


def _package_kernels() -> set[str]:
    found = set()
    for mod in pkgutil.walk_packages(stewart_pin.__path__, "stewart_pin."):
        if mod.name.startswith(("stewart_pin.analysis", "stewart_pin.control")):
            continue  # the analysis and control layers compile nothing
        module = importlib.import_module(mod.name)
        for name, obj in vars(module).items():
            if isinstance(obj, numba.core.registry.CPUDispatcher) and obj.py_func.__module__ == mod.name:
                found.add(f"{mod.name}:{name}")
    return found


#: Compiled helpers only ever called from other kernels, which compile them into themselves: they
#: keep no cache index of their own, so listing them would make every run look like a first one.
INNER = {"stewart_pin.model.velocity_map:_mm6", "stewart_pin.model.velocity_map:_cholesky_solve6"}


def test_every_compiled_function_of_the_package_is_listed():
    assert _package_kernels() - INNER == set(KERNELS)


_AFTER_WARM_UP = """
import numpy as np, stewart_pin as sp
from stewart_pin.kernels import KERNELS, _dispatcher, warm_up
from stewart_pin.simulation import simulate
from stewart_pin.simulation.plants import HydraulicPlant, LinearPlant
from stewart_pin.simulation.trajectory import Sine, SumOfSines

p = sp.StewartPlatform.from_urdf()
warm_up(p)
before = {k: len(_dispatcher(k).signatures) for k in KERNELS}
ref = SumOfSines(tuple(p.home_pose), {"z": (Sine(0.02, 0.5),)}, 0.2)

class Hold:
    def step(self, t, lengths, ref):
        return 0.5 * (ref.l - lengths) * 100

for plant in (LinearPlant(p, sp.HydraulicActuator()), HydraulicPlant(p)):
    simulate(plant, Hold(), ref, 0.05, nominal=None)
after = {k: len(_dispatcher(k).signatures) for k in KERNELS}
print(sorted(k for k in KERNELS if after[k] != before[k]))
"""


def test_after_the_warm_up_a_simulation_compiles_and_loads_nothing_more(tmp_path):
    """In a fresh interpreter (this process has loaded every kernel already): no dispatcher gains a signature.

    It runs in an empty folder, so it imports the installed package, not the source tree.
    """
    out = subprocess.run(
        [sys.executable, "-c", _AFTER_WARM_UP], capture_output=True, text=True, timeout=600, cwd=tmp_path
    )
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "[]", out.stdout


_COLD = """
import time
import stewart_pin as sp
from stewart_pin.kernels import KERNELS, needs_compiling, warm_up

assert len(needs_compiling()) == len(KERNELS)  # the cache folder is empty
steps = []
warm_up(sp.StewartPlatform.from_urdf(), lambda k, n, what: steps.append((k, n)), processes={processes})
print(needs_compiling())
print(steps[-1])
"""


def test_a_cold_warm_up_compiles_every_kernel(tmp_path):
    """On an empty cache, the warm-up (in two compiling processes) leaves nothing to compile: no later run says
    "compiling" again. A fresh interpreter, its own cache folder.

    The other way, step by step in one process (``processes=1``, or a half that failed in its
    process), calls the same steps (the next test: the two halves are every step once), so it
    compiles the same kernels; it is not compiled cold a second time here (about 30 s of CPU).
    """
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "cache"))
    out = subprocess.run(
        [sys.executable, "-c", _COLD.format(processes=2)],
        capture_output=True,
        text=True,
        timeout=900,
        cwd=tmp_path,
        env=env,
    )
    assert out.returncode == 0, out.stderr
    missing, last = out.stdout.strip().splitlines()[-2:]
    assert missing == "[]", missing
    k, n = (int(v) for v in last.strip("()").split(","))  # the progress reached its end
    assert k == n


def test_the_two_compiling_halves_are_every_warm_up_step_once_and_step_by_step_reaches_the_end():
    from stewart_pin.kernels import _GROUPS, _steps, needs_compiling, warm_up

    platform = stewart_pin.StewartPlatform.from_urdf()
    names = [what for what, _ in _steps(platform)]
    halves = [what for group in _GROUPS for what in group]
    assert sorted(halves) == sorted(names) and len(set(names)) == len(names)
    seen: list[tuple[int, int, str]] = []
    warm_up(platform, lambda k, n, what: seen.append((k, n, what)), processes=1)
    assert [(k, what) for k, _, what in seen] == list(enumerate(names, 1)) and seen[-1][1] == len(names)
    assert needs_compiling() == []


@numba.njit
def _scratch_pair(n: int, v: float) -> float:  # pragma: no cover - compiled
    a = stack_matrix(3, 3)  # literal sizes: reserved once, in the entry block
    b = stack_vector(n)  # a run-time size, where the call stands
    c = stack_matrix(n, 2)
    a.fill(v)
    b.fill(-v)
    c.fill(2.0 * v)
    return a.sum() + 2.0 * b[0] + b[n - 1] * n + c[n - 1, 1] + c.size


@numba.njit
def _many_scratch_calls(calls: int, n: int) -> float:  # pragma: no cover - compiled
    acc = 0.0
    for k in range(calls):
        acc += _scratch_pair(n, 1.0)
    return acc


def test_stack_scratch_arrays_are_distinct_sized_as_asked_and_freed_on_return():
    """``stack_vector`` / ``stack_matrix`` (the kernels' scratch instead of ``np.empty``): C-ordered arrays of
    the asked shape that never overlap, and a kernel called 200,000 times with 24 kB of run-time scratch
    (4.8 GB if the stack were not given back on each return) runs and gives each call's sum."""
    assert _scratch_pair(5, 2.0) == 9 * 2.0 - 2 * 2.0 - 5 * 2.0 + 4.0 + 10
    assert _many_scratch_calls(200_000, 1000) == 200_000 * (9.0 - 2.0 - 1000.0 + 2.0 + 2000)


@numba.njit
def _scratch_layout() -> tuple:  # pragma: no cover - compiled
    m = stack_matrix(2, 3)
    return m.shape, m.strides, m.flags.c_contiguous


def test_a_stack_matrix_is_c_ordered_with_the_asked_shape():
    assert _scratch_layout() == ((2, 3), (24, 8), True)
