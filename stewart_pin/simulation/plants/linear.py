"""The paper's linear cylinder model on the exact rigid body (Eq. 20-21): ``linear``.

The valve command maps to a cylinder force through ``K_sv``; the state is the pose and its
rate, ``x = [q, qd]`` (12).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np
import scipy.linalg

from ...model.actuator import HydraulicActuator
from ...model.platform import StewartPlatform
from ...model.state import ClosedChainState
from .base import NO_WRENCH, Disturbance, EndStops, Held, Plant, PoseStatePlant, RigErrors, steps_for_mode
from .kernels import linear_forward, linear_forward_batch, linear_leg_forces

if TYPE_CHECKING:  # pragma: no cover
    from ...rig import Rig, RigSummary

__all__ = ["LinearPlant"]


class LinearPlant(PoseStatePlant):
    """Eq. 20-21 on the exact rigid body: ``M_A ldd + C_A ld + f + friction = K_sv sat(u)``.

    Args:
        platform: The mechanism (its payload is the true payload).
        actuator: Cylinder parameters.
        disturbance: External generalised force on the platform as a function of
            time [N, N m] (shape (6,)), or ``None``.
        end_stops: End stops to clamp at, or ``None`` to stop the run with a
            :class:`~stewart_pin.errors.StrokeLimitError` when a leg leaves its stroke.
    """

    name = "linear"
    description = "Eq. 20-21: valve force K_sv sat(u) on the exact closed-chain rigid body"
    n_states = 12
    unused_rig_fields = ("hydraulics",)
    nominal_by_default = "analytic"  # the plant is Eq. 20 itself: its nominal model is exact at home
    #: RK4 steps per 10 ms sample that keep the pose within 1e-6 m of a 10 kHz
    #: RK4 reference on the paper motion (``docs/performance.md``).
    rk4_steps_per_sample = 3

    def __init__(
        self,
        platform: StewartPlatform,
        actuator: HydraulicActuator | None = None,
        disturbance: Disturbance | None = None,
        end_stops: EndStops | None = None,
    ) -> None:
        """Store the parts; nothing is computed until the first derivative."""
        self.platform = platform
        self.actuator = actuator if actuator is not None else HydraulicActuator()
        self.disturbance = disturbance
        self.end_stops = end_stops
        self.stroke = platform.stroke_limits
        act = self.actuator
        self._M_A = np.array(act.M_A, dtype=float)
        self._C_A = np.array(act.C_A, dtype=float)
        self._b = np.array(act.viscous_friction, dtype=float)
        self._fc = np.array(act.coulomb_friction, dtype=float)
        # the force law's constants in one array for the compiled fast path: C_A, b, F_c, M_A, v_s
        self._force_par = np.array([self._C_A, self._b, self._fc, self._M_A, np.full(6, act.coulomb_velocity)])

    @classmethod
    def from_rig(
        cls,
        rig: Rig,
        platform: StewartPlatform,
        errors: RigErrors = RigErrors(),
        disturbance: Disturbance | None = None,
    ) -> LinearPlant:
        """The rig's cylinders of Eq. 20, ``K_sv`` off by ``errors.ksv_error``, friction scaled."""
        return cls(platform, rig.actuator.with_errors(errors.ksv_error, errors.friction_scale), disturbance)

    @classmethod
    def static_load_problem(cls, rig: Rig, summary: RigSummary) -> tuple[str, str] | None:
        """The valve force ``K_sv u_max`` must exceed every leg's static load at home."""
        G = summary.static_leg_force
        if float(np.max(np.abs(G) / summary.linear_force_limit)) < 1.0:
            return None
        return (
            "actuator.K_sv",
            f"K_sv u_max = {summary.linear_force_limit.min():.0f} N cannot hold the static leg load "
            f"{np.abs(G).max():.0f} N at home (raise K_sv or u_max)",
        )

    def fastest_mode(self) -> float:
        """The fastest pole of the legs' damping at home [1/s]: the largest eigenvalue of ``(C_A, M~ + M_A)``."""
        home = self.platform.home_pose
        M = self.platform.cylinder_space_dynamics(home, np.zeros(6)).M + np.diag(self._M_A)
        return float(scipy.linalg.eigh(np.diag(self._C_A), M, eigvals_only=True).max())

    def steps_per_sample(self, dt: float) -> int:
        """At least :attr:`rk4_steps_per_sample`, more when the damping pole needs them (:func:`~.base.steps_for_mode`)."""
        return steps_for_mode(self.fastest_mode(), dt, minimum=self.rk4_steps_per_sample)

    def batch_form(self) -> tuple[Any, tuple[np.ndarray, ...]] | None:
        """:func:`~.kernels.linear_forward_batch` and ``(force_par, M_A)``; none with end stops, a disturbance or in a subclass.

        A subclass (the arm plant) changes the dynamics, so it has no batch form unless it declares its own.
        """
        if type(self) is not LinearPlant or self.end_stops is not None or self.disturbance is not None:
            return None
        return linear_forward_batch, (self._force_par, self._M_A)

    @classmethod
    def batch_hold_form(
        cls, plants: Sequence[Plant]
    ) -> Callable[[np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray]]:
        """``sat(u)`` and the valve force ``K_sv sat(u)`` of many runs at once (the same operations as :meth:`hold`, row by row).

        A subclass's plants (which may change :meth:`hold`) get the default: each plant's own calls.
        """
        own = [p for p in plants if type(p) is LinearPlant and isinstance(p, LinearPlant)]
        if len(own) != len(plants):
            return super().batch_hold_form(plants)
        u_max = np.array([[float(p.actuator.u_max)] for p in own])
        K_sv = np.array([np.broadcast_to(np.asarray(p.actuator.K_sv, dtype=np.float64), (6,)) for p in own])

        def rows(idx: np.ndarray, U: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
            A = np.minimum(np.maximum(U[idx], -u_max[idx]), u_max[idx])
            return A, K_sv[idx] * A

        return rows

    def initial_state(self, q0: np.ndarray) -> np.ndarray:
        """Rest at ``q0``: ``[q0, 0]``."""
        return np.concatenate([np.asarray(q0, dtype=float), np.zeros(6)])

    def applied_command(self, u: np.ndarray) -> np.ndarray:
        """``sat(u)`` at ``+-u_max``."""
        return self.actuator.saturate(u)

    def hold(self, u: np.ndarray, previous: Held | None = None) -> Held:
        """The valve force ``K_sv sat(u)`` [N] of a held command, shape (6,), with a workspace.

        ``previous``, the last sample's ``Held`` of this plant, lends its workspace (that
        sample's evaluations are over); without it a new one is made.
        """
        return Held(self.actuator.force(u), self.workspace(previous))

    def leg_forces(
        self, t: float, st: ClosedChainState, valve_force: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray | None]:
        """Eq. 20's leg forces ``K_sv sat(u) - C_A ld - F_fr(ld) - M_A Jdot qd`` with the end stops [N], and the wrench.

        The stroke is checked here (without end stops, a leg outside it is refused).
        """
        lengths, ld, bias = st.leg_kinematics()
        extra, w = self.external_forces(t, lengths, ld)
        f = np.empty(6)
        linear_leg_forces(valve_force, np.stack((lengths, ld, bias)), self.stroke, False, self._force_par, f)
        return f + extra, w

    def _acc(self, t: float, x: np.ndarray, valve_force: np.ndarray) -> tuple[np.ndarray, ClosedChainState]:
        st = self.platform.state(x[:6], x[6:12])
        f, w = self.leg_forces(t, st, valve_force)
        return st.accelerate(f, self._M_A, w), st

    def derivative(self, t: float, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """``[qd, qdd]`` under the command ``u`` [V] (through a state object)."""
        qdd, _ = self._acc(t, x, self.actuator.force(u))
        out = np.empty(12)
        out[:6] = x[6:12]
        out[6:] = qdd
        return out

    def held_derivative(self, t: float, x: np.ndarray, held: Held) -> np.ndarray:
        """``[qd, qdd]`` under the valve force of ``held = hold(u)``.

        The same operations as :meth:`derivative` through a state object, on the sample's
        workspace: no state object and no allocation per evaluation beyond the result.
        """
        work = held.work
        out = np.empty(12)
        wrench = NO_WRENCH if self.disturbance is None else self.wrench(t)
        if self.end_stops is None:  # one compiled call for Eq. 20's forces and Eq. 18's solve
            return self.held_fast(x, held, wrench, out, linear_forward, (self._force_par, self._M_A))
        legs = self.fill_kinematics(work, x)
        f = np.empty(6)
        linear_leg_forces(held.value, legs, self.stroke, False, self._force_par, f)
        f = self.with_end_stops(f, legs[0], legs[1])
        out[:6] = x[6:12]
        work.accelerate(f, self._M_A, wrench, out[6:])
        return out

    def leg_motion(self, t: float, x: np.ndarray, u: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``l, ld, ldd = J qdd + Jdot qd``."""
        qdd, st = self._acc(t, x, self.actuator.force(u))
        lengths, ld, _ = st.leg_kinematics()
        return lengths, ld, st.leg_acceleration(qdd)
