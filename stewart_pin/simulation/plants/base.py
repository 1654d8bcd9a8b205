"""What every plant is: the abstract base :class:`Plant` the simulator calls, and the parts plants share.

A plant declares its name, its state size and how many RK4 steps a control period needs,
and implements six methods (:meth:`Plant.initial_state`, :meth:`Plant.derivative`,
:meth:`Plant.leg_motion`, :meth:`Plant.applied_command`, :meth:`Plant.legs`,
:meth:`Plant.pose`). The rest have defaults a plant may override to be faster, with the
same results:

- :meth:`Plant.hold` / :meth:`Plant.held_derivative`: what depends on the held command
  alone is computed once per sample (default: nothing, the command itself is held);
- :meth:`Plant.held_leg_motion`: the leg motion at the start of a sample, read off the
  first RK4 stage (default: :meth:`Plant.leg_motion` evaluated again);
- :meth:`Plant.steps_per_sample`: the integrator's steps for a control period;
- :meth:`Plant.batch_form`: a compiled kernel for many runs at once (default: none);
- :meth:`Plant.from_rig` and :meth:`Plant.static_load_problem`: how a plant is built from a
  :class:`~stewart_pin.rig.Rig` and whether the rig can hold the platform at rest on it,
  so that a registered plant reaches every command without code elsewhere.

:class:`PoseStatePlant` is the shared part of plants whose state starts with the pose and
its rate ``[q, qd]`` (both built-in rigid-body plants).
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, ClassVar, NamedTuple

import numpy as np

from ...errors import InputError
from ...model.dynamics import EvaluationWorkspace
from ...model.kinematics import check_stroke
from ...model.platform import StewartPlatform

if TYPE_CHECKING:  # pragma: no cover
    from ...rig import Rig, RigSummary

__all__ = [
    "Plant",
    "PoseStatePlant",
    "Held",
    "EndStops",
    "Disturbance",
    "RigErrors",
    "RK4_STEP_RADIANS",
    "steps_for_mode",
]

#: An external generalised force on the platform as a function of time [N, N m], shape (6,).
Disturbance = Callable[[float], np.ndarray]


@dataclass(frozen=True)
class RigErrors:
    """How the true machine differs from its nominal rig, as a plant applies it when built from the rig.

    Attributes:
        ksv_error: Relative error of the valve gain: the true valve gives ``(1 + ksv_error)``
            times the nominal (force per volt on the linear plant, flow on the hydraulic one).
        friction_scale: Factor on the seal friction (viscous and Coulomb).
    """

    ksv_error: float = 0.0
    friction_scale: float = 1.0


class Plant(ABC):
    """The continuous system the simulator integrates between two control samples.

    Class attributes:
        name: The registered name (``"linear"``, ``"hydraulic"``, a user's).
        rk4_steps_per_sample: RK4 steps per control period that meet the plant's stated
            accuracy at the paper's 10 ms period (what :meth:`steps_per_sample` returns by default).
        description: One line for listings.
        nominal_by_default: How a scenario's ``nominal = "auto"`` gets the controllers' nominal
            model on this plant: ``"identified"`` (from an open-loop test on the plant, the
            default) or ``"analytic"`` (Eq. 22 from the model, for a plant that is Eq. 20 itself).

    Instance attributes:
        platform: The mechanism (its kinematics give the legs and the stroke).
        n_states: Length of the state vector.
    """

    name: ClassVar[str] = ""
    rk4_steps_per_sample: ClassVar[int] = 4
    description: ClassVar[str] = ""
    nominal_by_default: ClassVar[str] = "identified"
    platform: StewartPlatform
    n_states: int

    def __repr__(self) -> str:
        """One line: the plant's class, its registered name, its platform and state length."""
        return f"{type(self).__name__}({self.name or '?'} plant, {self.n_states} states, on {self.platform!r})"

    # ------------------------------------------------------------ required
    @abstractmethod
    def initial_state(self, q0: np.ndarray) -> np.ndarray:
        """State at rest at pose ``q0`` [m, rad] (holding the static load), shape (n_states,)."""

    @abstractmethod
    def derivative(self, t: float, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """``dx/dt`` at time ``t`` [s] and state ``x`` under the held valve command ``u`` [V], shape (n_states,)."""

    @abstractmethod
    def leg_motion(self, t: float, x: np.ndarray, u: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Leg lengths [m], velocities [m/s] and accelerations [m/s^2] at ``(t, x)`` under ``u``."""

    @abstractmethod
    def applied_command(self, u: np.ndarray) -> np.ndarray:
        """The command as the valve sees it (after saturation) [V], shape (6,)."""

    @abstractmethod
    def legs(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """True leg lengths [m] and velocities [m/s] of state ``x`` (new arrays)."""

    @abstractmethod
    def pose(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Pose ``[x y z roll pitch yaw]`` [m, rad] and its rate of state ``x`` (new arrays)."""

    # ------------------------------------------------------------ defaults
    def hold(self, u: np.ndarray, previous: Any = None) -> Any:
        """What the plant computes from a held command alone, once per sample (default: a copy of ``u``).

        Args:
            u: The valve command [V] held over the sample, shape (6,).
            previous: The last sample's result of this method (its arrays may be reused:
                that sample's evaluations are over), or ``None`` at the first sample.
        """
        return np.array(u, dtype=float)

    def held_derivative(self, t: float, x: np.ndarray, held: Any) -> np.ndarray:
        """``dx/dt`` given ``held = hold(u)``; equals ``derivative(t, x, u)`` (default: that call).

        Returns a contiguous float64 vector (the RK4 stage sums are compiled for it).
        """
        return np.ascontiguousarray(self.derivative(t, x, held), dtype=np.float64)

    def held_leg_motion(
        self, t: float, x: np.ndarray, u: np.ndarray, held: Any, xdot: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``l, ld, ldd`` at ``(t, x)`` right after ``xdot = held_derivative(t, x, held)``.

        Equals :meth:`leg_motion` ``(t, x, u)``; a plant may read it off the evaluation it just
        did instead of evaluating again (default: :meth:`leg_motion`).
        """
        return self.leg_motion(t, x, u)

    def steps_per_sample(self, dt: float) -> int:
        """RK4 steps for a control period ``dt`` [s] (default: :attr:`rk4_steps_per_sample`)."""
        return int(self.rk4_steps_per_sample)

    def fastest_mode(self) -> float | None:
        """The plant's fastest natural mode [rad/s] at home, or ``None`` if it does not know it."""
        return None

    def batch_form(self) -> tuple[Callable[..., None], tuple[np.ndarray, ...]] | None:
        """The compiled kernel that evaluates this plant's derivative for many runs at once, and this run's constants.

        ``None`` (the default): the plant has no batch form, and
        :func:`~stewart_pin.simulation.batch.simulate_batch` runs it alone through
        :func:`~stewart_pin.simulation.simulator.simulate`. A plant that returns one promises that the
        kernel's result for a run equals :meth:`held_derivative` bit for bit (a test checks the built-in ones).
        """
        return None

    @classmethod
    def batch_hold_form(
        cls, plants: Sequence[Plant]
    ) -> Callable[[np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray]]:
        """For plants of one batch: a function of ``(idx, U)`` giving the applied commands and held values of rows ``idx``.

        Row ``j`` of each (len(idx), 6) result equals ``plants[idx[j]].applied_command(U[idx[j]])``
        [V] and ``plants[idx[j]].hold(U[idx[j]]).value`` bit for bit. The default calls each plant's
        own methods; a plant class with a batch form may do it in a few array operations.
        """

        def each(idx: np.ndarray, U: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
            pairs = [(plants[i].applied_command(U[i]), plants[i].hold(U[i]).value) for i in idx.tolist()]
            if not pairs:
                return np.zeros((0, 6)), np.zeros((0, 6))
            return np.array([a for a, _ in pairs]), np.array([h for _, h in pairs])

        return each

    def gravity_load(self, t: np.ndarray, q: np.ndarray) -> np.ndarray:
        """The static load in leg space [N] at poses ``q`` (n, 6) and times ``t`` (n,): Eq. 19's ``G~(q)``.

        The gravity part of the perturbation of Eq. 22 (a plant that carries more than its
        platform, such as an arm, adds its weight).
        """
        return self.platform.dynamics.static_leg_forces_batch(np.asarray(q, dtype=float))

    def unmodelled_mode(self) -> float | None:
        """The slowest mode the nominal model of Eq. 22 leaves out [rad/s] at home, or ``None`` if none.

        What a controller's bandwidth must stay below (``LegLimits.unmodelled_mode``).
        """
        return None

    @classmethod
    def from_rig(
        cls,
        rig: Rig,
        platform: StewartPlatform,
        errors: RigErrors = RigErrors(),
        disturbance: Disturbance | None = None,
    ) -> Plant:
        """The plant of a rig's machine on ``platform`` (which carries the run's payload).

        Args:
            rig: The machine: its actuator, hydraulics and limits.
            platform: The rig's platform with the payload of the run.
            errors: How the true machine differs from the rig (the nominal).
            disturbance: An external wrench on the platform against time, or ``None``.

        A plant that cannot be built from a rig alone (one that needs parameters of its own)
        keeps this default, which refuses.
        """
        raise InputError("plant", f"{cls.__name__} cannot be built from a rig: construct it directly")

    #: Rig fields (``part.field`` or a whole ``part``) this plant does not use: a scenario that sets
    #: one, or a sweep over one, gets a warning naming it.
    unused_rig_fields: ClassVar[tuple[str, ...]] = ()

    @classmethod
    def uses_field(cls, name: str) -> bool:
        """Whether the rig field ``name`` (``hydraulics.rated_flow``) changes this plant."""
        return not any(name == f or name.startswith(f + ".") for f in cls.unused_rig_fields)

    @classmethod
    def sizing_warnings(cls, summary: RigSummary, leg_speed: np.ndarray) -> list[str]:
        """What the rig cannot do on this plant for desired leg speeds [m/s] of shape (n, 6) (default: nothing)."""
        return []

    @classmethod
    def static_load_problem(cls, rig: Rig, summary: RigSummary) -> tuple[str, str] | None:
        """Why the rig cannot hold its platform at rest on this plant, as ``(field, message)``, or ``None``."""
        return None


#: RK4's step, as a fraction of the fastest mode's period, that "auto" steps keep to: ``h omega_max <=
#: RK4_STEP_RADIANS``. RK4 is stable up to 2.83 rad on the imaginary axis; 0.65 rad is where the
#: reference rig's hydraulic plant (fastest coupled oil-column mode 117 Hz) gets its 12 steps per
#: 10 ms, the count that keeps its pose within 1e-6 m of a 10 kHz reference (``docs/performance.md``);
#: the error of a step falls as its fifth power, so the same angle holds the same accuracy on any rig.
RK4_STEP_RADIANS = 0.65


def steps_for_mode(omega: float, dt: float, minimum: int = 1) -> int:
    """RK4 steps over ``dt`` [s] that keep ``h omega <= RK4_STEP_RADIANS`` for a mode of ``omega`` [rad/s]."""
    if not (math.isfinite(omega) and omega >= 0):
        raise InputError("fastest mode", f"must be a finite frequency >= 0 [rad/s], got {omega!r}")
    return max(minimum, int(math.ceil(omega * dt / RK4_STEP_RADIANS - 1e-9)))


class Held(NamedTuple):
    """What a pose-state plant keeps over one control sample: the held command's value and a workspace.

    Attributes:
        value: The command as the plant uses it over the sample (valve force [N] on the
            linear plant, spool command in [-1, 1] on the hydraulic one), shape (6,).
        work: The arrays for the sample's derivative evaluations
            (:class:`~stewart_pin.model.dynamics.EvaluationWorkspace`), lent on to the next
            sample's ``hold(u, previous)``.
    """

    value: np.ndarray
    work: EvaluationWorkspace


@dataclass(frozen=True)
class EndStops:
    """Stiff spring-damper end stops at the stroke limits, used when a run asks for them (``docs/physics.md``, "End stops").

    Attributes:
        stiffness: Contact stiffness [N/m].
        damping: Contact damping [N s/m].
    """

    stiffness: float = 2.0e6
    damping: float = 2.0e4

    def force(self, lengths: np.ndarray, ld: np.ndarray, stroke: np.ndarray) -> np.ndarray:
        """Force on each leg past an end stop [N] (pushes back into the stroke), shape (6,)."""
        below = np.minimum(lengths - stroke[:, 0], 0.0)
        above = np.maximum(lengths - stroke[:, 1], 0.0)
        pen = below + above
        return np.where(pen != 0.0, -self.stiffness * pen - self.damping * ld, 0.0)


#: The wrench of a plant without a disturbance.
NO_WRENCH = np.zeros(6)


class PoseStatePlant(Plant):
    """Shared by plants whose state starts with ``[q, qd]``: legs, pose, end stops, the fast path.

    A subclass sets ``platform``, ``end_stops``, ``disturbance`` and ``stroke`` (the
    platform's stroke limits [m], (6, 2)) in its constructor.
    """

    end_stops: EndStops | None
    disturbance: Disturbance | None
    stroke: np.ndarray

    def external_forces(self, t: float, lengths: np.ndarray, ld: np.ndarray) -> tuple[Any, np.ndarray | None]:
        """End-stop leg forces [N] (or the stroke check, without end stops) and the external wrench at ``t``."""
        if self.end_stops is None:
            check_stroke(lengths, self.stroke)
            extra: Any = 0.0
        else:
            extra = self.end_stops.force(lengths, ld, self.stroke)
        return extra, self.wrench(t)

    def wrench(self, t: float) -> np.ndarray | None:
        """The external generalised force on the platform at ``t`` [N, N m], or ``None``."""
        return None if self.disturbance is None else np.asarray(self.disturbance(t), dtype=float)

    def with_end_stops(self, f: np.ndarray, lengths: np.ndarray, ld: np.ndarray) -> np.ndarray:
        """Leg forces ``f`` plus the end stops' (``f`` itself without them: the force law checked the stroke)."""
        return f if self.end_stops is None else f + self.end_stops.force(lengths, ld, self.stroke)

    def workspace(self, previous: Held | None) -> EvaluationWorkspace:
        """``previous``'s workspace if it is one of this platform's dynamics, else a new one."""
        if previous is not None and previous.work.dynamics is self.platform.dynamics:
            return previous.work
        return self.platform.dynamics.workspace()

    def fill_kinematics(self, work: EvaluationWorkspace, x: np.ndarray) -> np.ndarray:
        """The leg rows ``l, J qd, Jdot qd`` (3, 6) of state ``x``, in ``work``; a non-finite state is refused."""
        if not work.kinematics(x):
            self.refuse_non_finite(x)
        return work.legs

    def refuse_non_finite(self, x: np.ndarray) -> None:
        """Raise the platform's error naming the non-finite entry of ``x``."""
        self.platform.state(x[:6], x[6:12])
        raise InputError("x", "holds a NaN or inf")  # pragma: no cover - state() raises first

    def held_fast(
        self,
        x: np.ndarray,
        held: Held,
        wrench: np.ndarray,
        out: np.ndarray,
        forward: Callable[..., int],
        params: tuple[np.ndarray, ...],
    ) -> np.ndarray:
        """The derivative without end stops through the plant's compiled ``forward`` (one call after Pinocchio's).

        ``forward(M, h, S, rows, support, command, legs, stroke, *params, wrench, x, out)`` fills
        ``out`` and returns the first leg outside its stroke, or -1.
        """
        work = held.work
        terms = work.terms(x)
        if terms is None:
            self.refuse_non_finite(x)
        legs, stroke = work.legs, self.stroke
        M, h = terms  # type: ignore[misc]
        if forward(M, h, work.S, work.rows, work.support, held.value, legs, stroke, *params, wrench, x, out) >= 0:
            check_stroke(legs[0], stroke)  # raises, naming the leg
        return out

    def legs(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Leg lengths and velocities from the pose state (new arrays)."""
        rows = EvaluationWorkspace.leg_rows(self.platform.dynamics, x)
        if rows is None:
            self.refuse_non_finite(x)
        return rows[0].copy(), rows[1].copy()  # type: ignore[index]

    def pose(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(q, qd)``: the first twelve states."""
        return x[:6].copy(), x[6:12].copy()

    def held_leg_motion(
        self, t: float, x: np.ndarray, u: np.ndarray, held: Held, xdot: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``l, ld, ldd`` read off the workspace of the ``held_derivative`` that returned ``xdot``."""
        legs = held.work.legs
        return legs[0].copy(), legs[1].copy(), held.work.leg_acceleration(xdot[6:12])
