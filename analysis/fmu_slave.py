"""The co-simulation FMU's model: a rig's plant with six valve commands in, legs and pose out.

:func:`stewart_pin.analysis.fmu.build_fmu` copies this file into the FMU (pythonfmu's format,
FMI 2.0 co-simulation) beside ``plant.toml``, the scenario file that names the rig, the plant
and the machine's errors. The FMU runs the package's own plant and integrator: each
``doStep`` holds the six commands over the step, as the package's simulator does over a
control period (``plant.hold``), and takes the plant's RK4 steps for that step size
(``steps_per_sample``, from the plant's fastest mode unless the scenario sets it).

Variables (FMI names, SI units):

- inputs ``u1`` ... ``u6``: valve commands [V] (saturated at the rig's ``u_max`` by the plant);
- outputs ``l1`` ... ``l6`` [m], ``ld1`` ... ``ld6`` [m/s]: leg lengths and rates; ``x``, ``y``,
  ``z`` [m], ``roll``, ``pitch``, ``yaw`` [rad]: the platform pose (``R = Rz Ry Rx``);
- parameters ``x0``, ``y0``, ``z0``, ``roll0``, ``pitch0``, ``yaw0``: the pose it starts from at rest
  (default: the rig's home pose).

A step the plant refuses (a leg leaves its stroke, a non-finite state) ends the simulation
with the plant's message logged (``doStep`` returns an error).

The FMU needs a Python with ``stewart-pin`` installed where it runs (pythonfmu's FMUs run the
Python interpreter they find).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Real
from pythonfmu.enums import Fmi2Status
from stewart_pin.analysis.fmu import plant_from_file

from stewart_pin.errors import StewartError
from stewart_pin.simulation.simulator import rk4

__all__ = ["StewartPinPlant"]

LEGS = tuple(range(1, 7))
POSE = ("x", "y", "z", "roll", "pitch", "yaw")


class StewartPinPlant(Fmi2Slave):
    """One rig's plant as an FMI 2.0 co-simulation slave."""

    author = "stewart-pin"
    description = "Hydraulic Stewart platform: the exact closed-chain rigid body (Pinocchio) and its cylinders"

    def __init__(self, **kwargs: Any) -> None:
        """Build the plant from the ``plant.toml`` beside this file and register the variables."""
        super().__init__(**kwargs)
        self._plant, self._fixed_steps = plant_from_file(Path(self.resources) / "plant.toml")
        self._held: Any = None
        self._steps: dict[float, int] = {}
        self._u = np.zeros(6)
        self._legs = np.zeros((2, 6))
        self._pose = np.zeros(6)
        self._start = np.array(self._plant.platform.home_pose, dtype=float)
        self._x = self._plant.initial_state(self._start)
        inp, out, par = Fmi2Causality.input, Fmi2Causality.output, Fmi2Causality.parameter
        for i in LEGS:
            self.register_variable(self._real(f"u{i}", self._u, i - 1, inp, f"valve command of leg {i} [V]"))
        for k, (what, unit) in enumerate((("l", "length [m]"), ("ld", "rate [m/s]"))):
            for i in LEGS:
                self.register_variable(self._real(f"{what}{i}", self._legs[k], i - 1, out, f"leg {i} {unit}"))
        for j, name in enumerate(POSE):
            unit = "[m]" if j < 3 else "[rad]"
            self.register_variable(self._real(name, self._pose, j, out, f"platform {name} {unit}"))
            self.register_variable(self._real(f"{name}0", self._start, j, par, f"start pose {name} {unit}"))
        self._outputs()

    @staticmethod
    def _real(name: str, a: np.ndarray, i: int, causality: Fmi2Causality, description: str) -> Real:
        """A variable held in ``a[i]``: inputs and parameters settable, outputs read-only."""

        def get() -> float:
            return float(a[i])

        def set_(value: float) -> None:
            a[i] = float(value)

        if causality == Fmi2Causality.output:
            return Real(name, causality=causality, description=description, getter=get)
        variability = Fmi2Variability.fixed if causality == Fmi2Causality.parameter else Fmi2Variability.continuous
        return Real(name, causality=causality, variability=variability, start=float(a[i]), description=description,
                    getter=get, setter=set_)  # fmt: skip

    def exit_initialization_mode(self) -> None:
        """At rest at the start pose ``x0`` ... ``yaw0`` (as set during initialisation)."""
        self._x = self._plant.initial_state(self._start.copy())
        self._held = None
        self._outputs()

    def _outputs(self) -> None:
        lengths, ld = self._plant.legs(self._x)
        self._legs[0], self._legs[1] = lengths, ld
        self._pose[:] = self._plant.pose(self._x)[0]

    def do_step(self, current_time: float, step_size: float) -> bool:
        """Hold the inputs over ``[t, t + h]`` and take the plant's RK4 steps (the simulator's ``_advance``)."""
        plant = self._plant
        steps = self._fixed_steps or self._steps.get(step_size)
        if steps is None:
            steps = self._steps[step_size] = plant.steps_per_sample(step_size)
        try:
            held = self._held = plant.hold(self._u.copy(), self._held)
            x = rk4(lambda tt, xx: plant.held_derivative(tt, xx, held), current_time, self._x, step_size, steps)
        except StewartError as exc:
            self.log(f"the plant failed during [{current_time:.6g}, {current_time + step_size:.6g}] s: {exc}",
                     Fmi2Status.error)  # fmt: skip
            return False
        if not np.all(np.isfinite(x)):
            self.log(f"the plant state became non-finite at {current_time + step_size:.6g} s", Fmi2Status.error)
            return False
        self._x = x
        self._outputs()
        return True
