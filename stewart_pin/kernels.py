"""The compiled (numba) kernels: whether they are cached on disk, and compiling them up front.

The kernels compile on their first call and are cached in the user's cache folder
(:func:`stewart_pin.jit.cache_dir`), so only the first run after installing pays for it
(about 10-15 s on a 2-core machine). :func:`needs_compiling` tells
whether that run is now; :func:`warm_up` compiles everything a simulation uses
(on a cold cache in two processes side by side), so a command can say what it is
doing and so worker processes forked afterwards inherit the compiled code instead
of compiling it again.
"""

from __future__ import annotations

import importlib
import multiprocessing as mp
import os
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor, as_completed
from typing import Any

import numpy as np

from .model.actuator import HydraulicActuator
from .simulation.batch import batch_derivative
from .simulation.plants import HydraulicPlant, LinearPlant
from .simulation.plants.kernels import batch_leg_acceleration, batch_stage, batch_update
from .simulation.simulator import rk4

__all__ = ["KERNELS", "needs_compiling", "warm_up", "COMPILE_SECONDS"]

#: Every compiled function, as ``module:function``.
KERNELS = (
    "stewart_pin.model.rotations:rotation_and_rate_map",
    "stewart_pin.model.rotations:rate_map_dot_into",
    "stewart_pin.model.rotations:rpy_quaternion_into",
    "stewart_pin.model.rotations:_batch_rotations",
    "stewart_pin.model.rotations:_batch_rate_dots",
    "stewart_pin.model.kinematics:leg_vector",
    "stewart_pin.model.kinematics:jacobian_row",
    "stewart_pin.model.kinematics:inverse_and_condition",
    "stewart_pin.model.kinematics:_batch_condition",
    "stewart_pin.model.kinematics:pose_kernel",
    "stewart_pin.model.kinematics:first_leg_outside",
    "stewart_pin.model.kinematics:unit_asin",
    "stewart_pin.model.velocity_map:tree_state_kernel",
    "stewart_pin.model.velocity_map:packed_state_kernel",
    "stewart_pin.model.velocity_map:leg_acceleration_kernel",
    "stewart_pin.model.velocity_map:reduce_dynamics",
    "stewart_pin.model.velocity_map:solve_forward_dynamics",
    "stewart_pin.model.velocity_map:tree_configurations",
    "stewart_pin.model.velocity_map:static_leg_forces_kernel",
    "stewart_pin.model.actuator:seal_friction",
    "stewart_pin.model.actuator:_friction_batch",
    "stewart_pin.simulation.plants.kernels:hydraulic_rates",
    "stewart_pin.simulation.plants.kernels:linear_leg_forces",
    "stewart_pin.simulation.plants.kernels:hydraulic_leg_forces",
    "stewart_pin.simulation.plants.kernels:pose_rates",
    "stewart_pin.simulation.plants.kernels:linear_forward",
    "stewart_pin.simulation.plants.kernels:hydraulic_forward",
    "stewart_pin.simulation.plants.kernels:batch_kinematics",
    "stewart_pin.simulation.plants.kernels:batch_leg_acceleration",
    "stewart_pin.simulation.plants.kernels:linear_forward_batch",
    "stewart_pin.simulation.plants.kernels:hydraulic_forward_batch",
    "stewart_pin.simulation.plants.kernels:batch_stage",
    "stewart_pin.simulation.plants.kernels:batch_update",
    "stewart_pin.simulation.simulator:rk4_stage",
    "stewart_pin.simulation.simulator:rk4_update",
)

#: What a cold compile of everything takes [s] on a 2-core machine, for the message that announces it
#: (``benchmarks/bench_main_job.py`` times the whole first run; ``docs/performance.md``).
COMPILE_SECONDS = 11


def _dispatcher(spec: str) -> Any:
    module, name = spec.split(":")
    return getattr(importlib.import_module(module), name)


def needs_compiling() -> list[str]:
    """The kernels with no on-disk cache index yet (empty when a run will start at full speed).

    An index that exists but is stale (the source changed) is recompiled
    silently by numba; this check only sees missing ones, which is what a first
    run after installing has.
    """
    missing = []
    for spec in KERNELS:
        cache = getattr(_dispatcher(spec), "_cache", None)
        index = getattr(getattr(cache, "_cache_file", None), "_index_path", None)
        if index is None or not os.path.exists(index):
            missing.append(spec)
    return missing


#: The warm-up's steps in two groups of about equal compile time that share few kernels: the
#: state-object paths, and the simulator's paths (each plant's on a workspace, the stage sums).
_GROUPS = (
    ("kinematics", "workspace", "closed-chain state", "reduced dynamics", "forward dynamics",
     "Jacobian rate and friction", "static load", "linear plant", "hydraulic plant"),
    ("linear plant (simulator)", "hydraulic plant (simulator)", "integrator", "batched plants"),
)  # fmt: skip


def _steps(platform: Any) -> list[tuple[str, Callable[[], Any]]]:
    """The warm-up's steps: each exercises a path a simulation or a model call takes."""
    q = platform.home_pose
    qd = np.full(6, 0.01)
    u = np.zeros(6)
    x = np.r_[q, qd]
    return [
        ("kinematics", lambda: platform.forward_kinematics(platform.leg_lengths(q))),
        ("workspace", lambda: platform.kinematics.workspace_mask(np.tile(q, (2, 1)))),
        ("closed-chain state", lambda: platform.state(q, qd)),
        ("reduced dynamics", lambda: platform.cylinder_space_dynamics(q, qd)),
        ("forward dynamics", lambda: platform.forward_dynamics(q, qd, np.zeros(6))),
        ("Jacobian rate and friction", lambda: (platform.leg_jacobian_dot(q, qd), HydraulicActuator().friction(u))),
        ("static load", lambda: platform.dynamics.static_leg_forces_batch(np.tile(q, (2, 1)))),
        ("linear plant (simulator)", lambda: _held(LinearPlant(platform, HydraulicActuator()), x, u)),
        ("hydraulic plant (simulator)", lambda: _held(HydraulicPlant(platform), None, u)),
        ("linear plant", lambda: _state_path(LinearPlant(platform, HydraulicActuator()), x, u)),
        ("hydraulic plant", lambda: _state_path(HydraulicPlant(platform), None, u)),
        ("integrator", _integrator),
        ("batched plants", lambda: _batched(platform, x, u)),
    ]


def warm_up(
    platform: Any, progress: Callable[[int, int, str], None] | None = None, *, processes: int | None = None
) -> None:
    """Compile (or load from the cache) every kernel a simulation on ``platform`` calls.

    On a cold cache (:func:`needs_compiling`) and with two cores or more, two processes
    compile the two halves of the kernels side by side and write them to the cache, which
    this process then loads (``docs/performance.md`` has the times); a half
    that fails to compile there is compiled here, step by step, so the outcome is the same.

    Args:
        platform: A :class:`~stewart_pin.StewartPlatform`.
        progress: Called as ``progress(done, total, what)`` after each step (after each half
            when the halves compile in parallel).
        processes: Compile in this many processes on a cold cache (``None``: 2 if this
            process may use two cores, else 1; 1: here, step by step).

    """
    steps = _steps(platform)
    names = [what for what, _ in steps]
    if processes is None:
        processes = 2 if len(os.sched_getaffinity(0)) >= 2 else 1
    done_in_parallel = processes > 1 and bool(needs_compiling()) and _compile_in_processes(platform, progress, names)
    for k, (what, fn) in enumerate(steps, 1):
        fn()  # a load from the cache if the halves compiled
        if progress is not None and not done_in_parallel:
            progress(k, len(steps), what)
    if progress is not None and done_in_parallel:
        progress(len(steps), len(steps), "loaded")


def _compile_in_processes(platform: Any, progress: Callable[[int, int, str], None] | None, names: list[str]) -> bool:
    """Compile each of :data:`_GROUPS` in its own process (they write the cache); ``True`` if all of them did."""
    context = mp.get_context("fork" if "fork" in mp.get_all_start_methods() else "spawn")
    total, done, ok = len(names), 0, True
    try:
        with ProcessPoolExecutor(max_workers=len(_GROUPS), mp_context=context) as pool:
            futures = {pool.submit(_compile_group, platform, group): group for group in _GROUPS}
            for fut in as_completed(futures):
                group = futures[fut]
                ok = ok and fut.exception() is None
                done += len(group)
                if progress is not None:
                    progress(min(done, total - 1), total, " + ".join(group))
    except (OSError, RuntimeError):  # no processes here (a sandbox, a broken pool): compile in this one
        return False
    return ok


def _compile_group(platform: Any, group: tuple[str, ...]) -> None:
    """Run the named warm-up steps (in a compiling process)."""
    steps = dict(_steps(platform))
    for what in group:
        steps[what]()


def _batched(platform: Any, x: np.ndarray, u: np.ndarray) -> None:
    """The batch loop's kernels: both plants' batch forms, a stage sum and an update over the batch, the leg accelerations."""
    linear = [LinearPlant(platform, HydraulicActuator())] * 2
    batch_derivative(linear, np.tile(x, (2, 1)), np.tile(u, (2, 1)))
    hydraulic = [HydraulicPlant(platform)] * 2
    X = np.tile(hydraulic[0].initial_state(platform.home_pose), (2, 1))
    K = batch_derivative(hydraulic, X, np.tile(u, (2, 1)))
    idx = np.arange(2, dtype=np.int64)
    batch_stage(idx, X, 0.5, K, np.empty_like(X))
    batch_update(idx, X, 0.1, K, K, K, K)
    d = platform.dynamics
    work = np.zeros((2, d._nq + 14 * d._nv + 18))  # the leg accelerations of Psi: batched, then one run's
    batch_leg_acceleration(idx, work, d._nq, d._nv, d.kernel_rows, K, np.empty((2, 6)))
    d.leg_acceleration(
        work[0, d._nq + d._nv : d._nq + 7 * d._nv].reshape(d._nv, 6), work[0, -18:].reshape(3, 6), K[0, 6:12]
    )


def _held(plant: Any, x: np.ndarray | None, u: np.ndarray) -> Any:
    """The simulator's path of a plant: its derivative on a workspace (``x``: the plant's rest state)."""
    x = plant.initial_state(plant.platform.home_pose) if x is None else x
    return plant.held_derivative(0.0, x, plant.hold(u))


def _state_path(plant: Any, x: np.ndarray | None, u: np.ndarray) -> Any:
    """A plant's derivative through a state object (``x``: the plant's rest state)."""
    x = plant.initial_state(plant.platform.home_pose) if x is None else x
    return plant.derivative(0.0, x, u)


def _integrator() -> Any:
    """The RK4 stage sums, on a decaying scalar state."""
    return rk4(lambda t, x: -x, 0.0, np.ones(1), 0.01, 1)
