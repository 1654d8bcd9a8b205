"""Servo-valve-controlled differential cylinders on the exact rigid body: ``hydraulic``.

A servo valve per leg (second order, saturated spool), orifice flow with the square-root
pressure law on each control edge, two chamber pressures with bulk modulus and
stroke-dependent volumes, internal leakage, and the cylinder force ``A_A p_A - A_B p_B``;
``x = [q, qd, x_v, x_v', p_A, p_B]`` (36).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import replace
from typing import TYPE_CHECKING, Any

import numpy as np
import scipy.linalg

from ...model.actuator import HydraulicActuator
from ...model.hydraulics import HydraulicParameters
from ...model.platform import StewartPlatform
from ...model.state import ClosedChainState
from .base import NO_WRENCH, Disturbance, EndStops, Held, Plant, PoseStatePlant, RigErrors, steps_for_mode
from .kernels import hydraulic_forward, hydraulic_forward_batch, hydraulic_leg_forces

if TYPE_CHECKING:  # pragma: no cover
    from ...rig import Rig, RigSummary

__all__ = ["HydraulicPlant"]


class HydraulicPlant(PoseStatePlant):
    """Servo-valve-controlled differential cylinders on the exact rigid body.

    Per leg, with spool opening ``x_v`` in [-1, 1], cap-side pressure ``p_A`` and
    rod-side ``p_B``:

    .. math::
        \\ddot x_v = \\omega_v^2 (u/u_{max} - x_v) - 2 \\zeta \\omega_v \\dot x_v

        Q_A = K x_v \\sqrt[s]{p_s - p_A}\\ (x_v>0), \\; K x_v \\sqrt[s]{p_A - p_r}\\ (x_v<0)

        \\dot p_A = \\frac{\\beta}{V_A}(Q_A - A_A \\dot l - C_l (p_A - p_B)), \\quad
        \\dot p_B = \\frac{\\beta}{V_B}(Q_B + A_B \\dot l + C_l (p_A - p_B))

        M_A \\ddot l + f + F_{fr} = A_A p_A - A_B p_B

    with ``V_A = V_0 + A_A (l - l_min)``, ``V_B = V_0 + A_B (l_max - l)`` and the
    signed square root rounded below ``smoothing_pressure``. The spool is
    clamped at its stops (its rate is zeroed there).

    Args:
        platform: The mechanism.
        hydraulics: Valve and cylinder parameters.
        actuator: Supplies the seal friction, ``M_A`` and the valve limit ``u_max`` (its ``K_sv``, ``C_A`` are unused).
        disturbance: External generalised force on the platform (time -> (6,)), or ``None``.
        end_stops: As in :class:`LinearPlant`.
    """

    name = "hydraulic"
    description = "servo valve, orifice flow, chamber pressures and leakage per leg on the exact rigid body"
    n_states = 36
    unused_rig_fields = ("actuator.K_sv", "actuator.C_A")  # the flow law and the chambers replace them
    #: The reference rig's RK4 steps per 10 ms sample (what :meth:`steps_per_sample` derives there).
    rk4_steps_per_sample = 12

    def __init__(
        self,
        platform: StewartPlatform,
        hydraulics: HydraulicParameters | None = None,
        actuator: HydraulicActuator | None = None,
        disturbance: Disturbance | None = None,
        end_stops: EndStops | None = None,
    ) -> None:
        """Store the parts and precompute areas and gains."""
        self.platform = platform
        self.hydraulics = hp = hydraulics if hydraulics is not None else HydraulicParameters()
        self.actuator = actuator if actuator is not None else HydraulicActuator(C_A=0.0)
        self.disturbance = disturbance
        self.end_stops = end_stops
        self.stroke = platform.stroke_limits
        self._M_A = np.asarray(self.actuator.M_A, dtype=float)
        self._wv = 2 * math.pi * hp.valve_frequency
        self._AA, self._AB = hp.area_cap, hp.area_rod
        self._K = hp.flow_gain
        self._par = np.array(
            [
                hp.supply_pressure,
                hp.return_pressure,
                hp.bulk_modulus,
                self._AA,
                self._AB,
                hp.dead_volume,
                self._K,
                self._wv,
                hp.valve_damping,
                hp.leakage,
                hp.smoothing_pressure,
            ]
        )
        act = self.actuator  # the seal friction and M_A for the compiled fast path: b, F_c, M_A, v_s
        self._force_par = np.array(
            [
                np.broadcast_to(np.asarray(act.viscous_friction, dtype=float), (6,)),
                np.broadcast_to(np.asarray(act.coulomb_friction, dtype=float), (6,)),
                np.broadcast_to(self._M_A, (6,)),
                np.full(6, act.coulomb_velocity),
            ]
        )

    @classmethod
    def from_rig(
        cls,
        rig: Rig,
        platform: StewartPlatform,
        errors: RigErrors = RigErrors(),
        disturbance: Disturbance | None = None,
    ) -> HydraulicPlant:
        """The rig's valves and cylinders; friction scaled by ``errors.friction_scale``.

        A ``K_sv`` error on a flow-controlled valve is a flow error: the true valve passes
        ``(1 + errors.ksv_error)`` times the flow of the nominal one at the same opening (the
        controllers' nominal model is identified on the nominal valve). The actuator's
        ``K_sv`` and ``C_A`` are not used here: the flow law and the chambers replace them.
        """
        hydraulics = rig.hydraulics
        if errors.ksv_error != 0.0:
            hydraulics = replace(hydraulics, rated_flow=hydraulics.rated_flow * (1.0 + errors.ksv_error))
        actuator = replace(rig.actuator.with_errors(0.0, errors.friction_scale), C_A=0.0)
        return cls(platform, hydraulics=hydraulics, actuator=actuator, disturbance=disturbance)

    @classmethod
    def sizing_warnings(cls, summary: RigSummary, leg_speed: np.ndarray) -> list[str]:
        """Legs that must move faster than the valve's rated flow allows (naming the flow that would do)."""
        return summary.speed_warnings(leg_speed)

    @classmethod
    def static_load_problem(cls, rig: Rig, summary: RigSummary) -> tuple[str, str] | None:
        """The stall forces at the supply pressure must exceed the static leg loads at home."""
        G = summary.static_leg_force
        if G.max() < summary.stall_push and -G.min() < summary.stall_pull:
            return None
        h = rig.hydraulics
        if G.max() >= summary.stall_push:
            return (
                "hydraulics.supply_pressure",
                f"{h.supply_pressure / 1e5:g} bar on a {h.bore_diameter * 1e3:g} mm bore gives {summary.stall_push:.0f} N; "
                f"the static leg load at home is {G.max():.0f} N (raise the pressure or the bore)",
            )
        return (
            "hydraulics.supply_pressure",
            f"{h.supply_pressure / 1e5:g} bar on a {h.bore_diameter * 1e3:g} mm bore and {h.rod_diameter * 1e3:g} mm rod "
            f"pulls at most {summary.stall_pull:.0f} N; a leg's static load at home pulls {-G.min():.0f} N "
            "(raise the pressure or the annulus: a wider bore or a thinner rod)",
        )

    def applied_command(self, u: np.ndarray) -> np.ndarray:
        """``u`` clipped at ``+-u_max`` (the spool's full opening)."""
        return self.actuator.saturate(u)

    @classmethod
    def batch_hold_form(
        cls, plants: Sequence[Plant]
    ) -> Callable[[np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray]]:
        """``sat(u)`` and the spool command ``sat(u) / u_max`` of many runs at once (the same operations as :meth:`hold`, row by row).

        A subclass's plants (which may change :meth:`hold`) get the default: each plant's own calls.
        """
        own = [p for p in plants if type(p) is HydraulicPlant and isinstance(p, HydraulicPlant)]
        if len(own) != len(plants):
            return super().batch_hold_form(plants)
        u_max = np.array([[float(p.actuator.u_max)] for p in own])

        def rows(idx: np.ndarray, U: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
            A = np.minimum(np.maximum(U[idx], -u_max[idx]), u_max[idx])
            return A, A / u_max[idx]

        return rows

    def initial_state(self, q0: np.ndarray) -> np.ndarray:
        """Rest at ``q0`` with spools centred and the pressures that hold the static load.

        With the valve closed the flows vanish, so any ``(p_A, p_B)`` is an
        equilibrium; the one chosen balances ``A_A p_A - A_B p_B = f_static``
        around the null-point pressure of a critically lapped valve,
        ``p_A A_A + p_B A_B = p_s (A_A + A_B) / 2`` shifted by the load.
        """
        q0 = np.asarray(q0, dtype=float)
        c = self.platform.cylinder_space_dynamics(q0, np.zeros(6))
        f = c.G  # static leg forces
        hp = self.hydraulics
        AA, AB = self._AA, self._AB
        # equal valve pressure drops on both edges at null: (p_s - p_A) = (p_B - p_r)
        # with A_A p_A - A_B p_B = f  ->  p_A (A_A + A_B) = f + A_B (p_s + p_r)
        pA = (f + AB * (hp.supply_pressure + hp.return_pressure)) / (AA + AB)
        pB = hp.supply_pressure + hp.return_pressure - pA
        return np.concatenate([q0, np.zeros(6), np.zeros(6), np.zeros(6), pA, pB])

    def oil_column_frequencies(self, q: np.ndarray | None = None) -> np.ndarray:
        """Natural frequencies of the oil columns on the rigid body at pose ``q`` (default: home) [rad/s], (6,).

        Each leg's hydraulic stiffness ``k_i = beta (A_A^2 / V_A + A_B^2 / V_B)`` against the
        cylinder-space inertia with the oil mass, ``M~ + M_A`` (Eq. 21): the square roots of the
        generalised eigenvalues of ``(diag(k), M~ + diag(M_A))``, the coupled modes of the six legs.
        """
        q = self.platform.home_pose if q is None else np.asarray(q, dtype=float)
        hp = self.hydraulics
        lengths = self.platform.leg_lengths(q)
        VA = hp.dead_volume + self._AA * np.maximum(lengths - self.stroke[:, 0], 0.0)
        VB = hp.dead_volume + self._AB * np.maximum(self.stroke[:, 1] - lengths, 0.0)
        k = hp.bulk_modulus * (self._AA**2 / VA + self._AB**2 / VB)
        M = self.platform.cylinder_space_dynamics(q, np.zeros(6)).M + np.diag(np.broadcast_to(self._M_A, (6,)))
        w2 = scipy.linalg.eigh(np.diag(k), M, eigvals_only=True)
        return np.sqrt(np.maximum(w2, 0.0))

    def unmodelled_mode(self) -> float:
        """The slowest oil-column mode at home [rad/s]: the nominal leg of Eq. 22 has no oil compliance."""
        return float(self.oil_column_frequencies().min())

    def fastest_mode(self) -> float:
        """The faster of the fastest oil-column mode at home and the spool's natural frequency [rad/s]."""
        return float(max(self.oil_column_frequencies().max(), self._wv))

    def steps_per_sample(self, dt: float) -> int:
        """RK4 steps per control period from the fastest mode (:func:`~.base.steps_for_mode`): 12 on the reference rig at 10 ms."""
        return steps_for_mode(self.fastest_mode(), dt)

    def batch_form(self) -> tuple[Any, tuple[np.ndarray, ...]] | None:
        """:func:`~.kernels.hydraulic_forward_batch` and ``(par, force_par, M_A)``; none with end stops, a disturbance or in a subclass."""
        if type(self) is not HydraulicPlant or self.end_stops is not None or self.disturbance is not None:
            return None
        return hydraulic_forward_batch, (self._par, self._force_par, self._M_A)

    def hold(self, u: np.ndarray, previous: Held | None = None) -> Held:
        """The spool command ``sat(u) / u_max`` in [-1, 1] of a held command, shape (6,), with a workspace.

        ``previous``: as for :meth:`LinearPlant.hold`.
        """
        return Held(self.applied_command(u) / self.actuator.u_max, self.workspace(previous))

    def _parts(self, t: float, x: np.ndarray, cmd: np.ndarray) -> tuple[np.ndarray, np.ndarray, ClosedChainState]:
        st = self.platform.state(x[:6], x[6:12])
        lengths, ld, bias = st.leg_kinematics()
        extra, w = self.external_forces(t, lengths, ld)  # the stroke is checked here
        out, f = np.empty(36), np.empty(6)
        hydraulic_leg_forces(
            x, np.stack((lengths, ld, bias)), cmd, self.stroke, False, self._par, self._force_par, out, f
        )
        return st.accelerate(f + extra, self._M_A, w), out[12:].reshape(4, 6), st

    def derivative(self, t: float, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """``[qd, qdd, x_v', x_v'', p_A', p_B']`` under the command ``u`` [V] (through a state object)."""
        qdd, rates, _ = self._parts(t, x, self.applied_command(u) / self.actuator.u_max)
        out = np.empty(36)
        out[:6] = x[6:12]
        out[6:12] = qdd
        out[12:] = rates.ravel()
        return out

    def held_derivative(self, t: float, x: np.ndarray, held: Held) -> np.ndarray:
        """``[qd, qdd, x_v', x_v'', p_A', p_B']`` under the spool command of ``held = hold(u)``.

        The same operations as :meth:`derivative` through a state object, on the run's workspace.
        """
        work = held.work
        out = np.empty(36)
        wrench = NO_WRENCH if self.disturbance is None else self.wrench(t)
        if self.end_stops is None:  # one compiled call for the valve, the chambers, the leg forces and Eq. 18's solve
            return self.held_fast(x, held, wrench, out, hydraulic_forward, (self._par, self._force_par, self._M_A))
        legs = self.fill_kinematics(work, x)
        f = np.empty(6)
        hydraulic_leg_forces(x, legs, held.value, self.stroke, False, self._par, self._force_par, out, f)
        f = self.with_end_stops(f, legs[0], legs[1])
        out[:6] = x[6:12]
        work.accelerate(f, self._M_A, wrench, out[6:12])
        return out

    def leg_motion(self, t: float, x: np.ndarray, u: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``l, ld, ldd``."""
        qdd, _, st = self._parts(t, x, self.applied_command(u) / self.actuator.u_max)
        lengths, ld, _ = st.leg_kinematics()
        return lengths, ld, st.leg_acceleration(qdd)

    def cylinder_force(self, x: np.ndarray) -> np.ndarray:
        """Hydraulic force ``A_A p_A - A_B p_B`` [N] of state ``x``, shape (6,)."""
        return self._AA * x[24:30] - self._AB * x[30:36]
