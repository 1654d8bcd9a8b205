"""The compiled (numba) kernels: whether they are cached on disk, and compiling them up front.

The kernels compile on their first call and are cached beside the installed
package (or under ``NUMBA_CACHE_DIR``), so only the first run after installing
pays for it (about 12-15 s on a 2-core machine). :func:`needs_compiling` tells
whether that run is now; :func:`warm_up` compiles everything a simulation uses,
step by step, so a command can say what it is doing and so worker processes
forked afterwards inherit the compiled code instead of compiling it again.
"""

from __future__ import annotations

import importlib
import os
from collections.abc import Callable
from typing import Any

import numpy as np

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
    "stewart_pin.model.velocity_map:tree_state_kernel",
    "stewart_pin.model.velocity_map:packed_state_kernel",
    "stewart_pin.model.velocity_map:reduce_dynamics",
    "stewart_pin.model.velocity_map:solve_forward_dynamics",
    "stewart_pin.model.actuator:seal_friction",
    "stewart_pin.model.actuator:_friction_batch",
    "stewart_pin.simulation.plants:_hydraulic_rates",
    "stewart_pin.simulation.plants:_linear_leg_forces",
    "stewart_pin.simulation.plants:_hydraulic_fast",
    "stewart_pin.simulation.plants:_linear_forward",
    "stewart_pin.simulation.plants:_hydraulic_forward",
    "stewart_pin.simulation.simulator:rk4_stage",
    "stewart_pin.simulation.simulator:rk4_update",
)

#: What a cold compile of everything took [s]: 14-15 s on a 2-core Intel Xeon machine with the 26 kernels
#: (12 s on a 2-core AMD EPYC one with 22); ``benchmarks/bench_main_job.py`` times the whole first run.
COMPILE_SECONDS = 15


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


def warm_up(platform: Any, progress: Callable[[int, int, str], None] | None = None) -> None:
    """Compile (or load from the cache) every kernel a simulation on ``platform`` calls.

    Args:
        platform: A :class:`~stewart_pin.StewartPlatform`.
        progress: Called as ``progress(done, total, what)`` after each step.

    """
    from .model.actuator import HydraulicActuator
    from .simulation.plants import HydraulicPlant, LinearPlant

    q = platform.home_pose
    qd = np.full(6, 0.01)
    u = np.zeros(6)
    steps: list[tuple[str, Callable[[], Any]]] = [
        ("kinematics", lambda: platform.forward_kinematics(platform.leg_lengths(q))),
        ("workspace", lambda: platform.kinematics.workspace_mask(np.tile(q, (2, 1)))),
        ("closed-chain state", lambda: platform.state(q, qd)),
        ("reduced dynamics", lambda: platform.cylinder_space_dynamics(q, qd)),
        ("forward dynamics", lambda: platform.forward_dynamics(q, qd, np.zeros(6))),
        ("linear plant", lambda: _linear(LinearPlant(platform, HydraulicActuator()), np.r_[q, qd], u)),
        ("hydraulic plant", lambda: _hydraulic(HydraulicPlant(platform), q, u)),
        ("integrator", _integrator),
    ]
    for k, (what, fn) in enumerate(steps, 1):
        fn()
        if progress is not None:
            progress(k, len(steps), what)


def _linear(plant: Any, x: np.ndarray, u: np.ndarray) -> Any:
    """Both of the plant's paths: through a state object, and the simulator's on a sample workspace."""
    plant.derivative(0.0, x, u)
    return plant.held_derivative(0.0, x, plant.hold(u))


def _hydraulic(plant: Any, q: np.ndarray, u: np.ndarray) -> Any:
    x = plant.initial_state(q)
    plant.derivative(0.0, x, u)
    return plant.held_derivative(0.0, x, plant.hold(u))


def _integrator() -> Any:
    """The RK4 stage sums, on a decaying scalar state."""
    from .simulation.simulator import _rk4

    return _rk4(lambda t, x: -x, 0.0, np.ones(1), 0.01, 1)
