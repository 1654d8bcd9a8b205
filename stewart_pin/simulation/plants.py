"""Plants the simulator integrates: the paper's linear cylinder model and a hydraulic one.

Both sit on the exact closed-chain rigid-body dynamics and expose the same
small interface (:class:`Plant`), so any controller runs on either.

``linear`` (Eq. 20-21): the valve command maps to a cylinder force through
``K_sv``; the state is the pose and its rate, ``x = [q, qd]`` (12).

``hydraulic``: a servo valve per leg (second order, saturated spool), orifice
flow with the square-root pressure law on each control edge, two chamber
pressures with bulk modulus and stroke-dependent volumes, internal leakage,
and the cylinder force ``A_A p_A - A_B p_B``; ``x = [q, qd, x_v, x_v', p_A, p_B]`` (36).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, NamedTuple, Protocol

import numba
import numpy as np

from ..errors import InputError, ParameterError
from ..model.actuator import HydraulicActuator, seal_friction
from ..model.dynamics import EvaluationWorkspace
from ..model.kinematics import check_stroke, first_leg_outside
from ..model.platform import StewartPlatform
from ..model.state import ClosedChainState
from ..model.velocity_map import solve_forward_dynamics
from ..params import check_number, check_per_leg

__all__ = ["Plant", "LinearPlant", "HydraulicParameters", "HydraulicPlant", "EndStops"]

Disturbance = Callable[[float], np.ndarray]


class Plant(Protocol):
    """What the simulator needs of a plant."""

    name: str
    platform: StewartPlatform
    n_states: int

    def initial_state(self, q0: np.ndarray) -> np.ndarray:
        """State at rest at pose ``q0`` (holding the static load)."""
        ...

    def derivative(self, t: float, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """``dx/dt`` under the valve command ``u`` [V] (held), shape (n_states,)."""
        ...

    def hold(self, u: np.ndarray, previous: Any = None) -> Any:
        """Optional: what the plant computes from a held command alone, once per sample (see :meth:`held_derivative`).

        A ``previous`` parameter is optional too: the simulator then passes the last sample's
        result, whose arrays the plant may reuse.
        """
        ...

    def held_derivative(self, t: float, x: np.ndarray, held: Any) -> np.ndarray:
        """Optional, with ``hold``: ``dx/dt`` given ``hold(u)``, equal to ``derivative(t, x, u)``."""
        ...

    def leg_motion(self, t: float, x: np.ndarray, u: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Leg lengths, velocities and accelerations at ``(t, x)`` under ``u``."""
        ...

    def applied_command(self, u: np.ndarray) -> np.ndarray:
        """The command as the valve sees it (after saturation) [V]."""
        ...

    def legs(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """True leg lengths [m] and velocities [m/s] of state ``x``."""
        ...

    def pose(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Pose [m, rad] and pose rate of state ``x``."""
        ...


class _PoseStatePlant:
    """Shared by plants whose state starts with ``[q, qd]``."""

    platform: StewartPlatform
    end_stops: EndStops | None
    disturbance: Disturbance | None
    _stroke: np.ndarray

    def _external_forces(self, t: float, lengths: np.ndarray, ld: np.ndarray) -> tuple[Any, np.ndarray | None]:
        """End-stop leg forces [N] (or the stroke check, without end stops) and the external wrench at ``t``."""
        if self.end_stops is None:
            check_stroke(lengths, self._stroke)
            extra: Any = 0.0
        else:
            extra = self.end_stops.force(lengths, ld, self._stroke)
        return extra, self._wrench(t)

    def _wrench(self, t: float) -> np.ndarray | None:
        """The external generalised force on the platform at ``t`` [N, N m], or ``None``."""
        return None if self.disturbance is None else np.asarray(self.disturbance(t), dtype=float)

    def _with_end_stops(self, f: np.ndarray, lengths: np.ndarray, ld: np.ndarray) -> np.ndarray:
        """Leg forces ``f`` plus the end stops' (``f`` itself without them: the force law checked the stroke)."""
        return f if self.end_stops is None else f + self.end_stops.force(lengths, ld, self._stroke)

    def _held_fast(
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
            _refuse_non_finite(self.platform, x)
        legs, stroke = work.legs, self._stroke
        M, h = terms  # type: ignore[misc]
        if forward(M, h, work.S, work.rows, work.support, held.value, legs, stroke, *params, wrench, x, out) >= 0:
            check_stroke(legs[0], stroke)  # raises, naming the leg
        return out

    def legs(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Leg lengths and velocities from the pose state (new arrays)."""
        rows = EvaluationWorkspace.leg_rows(self.platform.dynamics, x)
        if rows is None:
            self.platform.state(x[:6], x[6:12])  # names the non-finite entry
            raise InputError("x", "holds a NaN or inf")  # pragma: no cover - state() raises first
        return rows[0].copy(), rows[1].copy()

    def pose(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(q, qd)``: the first twelve states."""
        return x[:6].copy(), x[6:12].copy()

    def held_leg_motion(self, held: Held, xdot: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``l, ld, ldd`` at the state of the last ``held_derivative(t, x, held)``, which returned ``xdot``.

        What :meth:`leg_motion` computes at ``(t, x)`` under the held command, read off the
        run's workspace instead of evaluated again (the simulator records the true
        perturbation from it at each sample, from the first RK4 stage it needs anyway).
        """
        legs = held.work.legs
        return legs[0].copy(), legs[1].copy(), held.work.leg_acceleration(xdot[6:12])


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


def _workspace(platform: StewartPlatform, previous: Held | None) -> EvaluationWorkspace:
    """``previous``'s workspace if it is one of this platform's dynamics, else a new one."""
    if previous is not None and previous.work.dynamics is platform.dynamics:
        return previous.work
    return platform.dynamics.workspace()


def _fill_kinematics(platform: StewartPlatform, work: EvaluationWorkspace, x: np.ndarray) -> np.ndarray:
    """The leg rows ``l, J qd, Jdot qd`` (3, 6) of state ``x``, in ``work``; a non-finite state is refused."""
    if not work.kinematics(x):
        _refuse_non_finite(platform, x)
    return work.legs


def _refuse_non_finite(platform: StewartPlatform, x: np.ndarray) -> None:
    platform.state(x[:6], x[6:12])  # names the non-finite entry
    raise InputError("x", "holds a NaN or inf")  # pragma: no cover - state() raises first


@dataclass(frozen=True)
class EndStops:
    """Stiff spring-damper end stops at the stroke limits, used when a run asks for them.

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


class LinearPlant(_PoseStatePlant):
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
    n_states = 12
    #: RK4 steps per 10 ms sample that keep the pose within 1e-6 m of a 10 kHz
    #: RK4 reference on the paper motion (3: 2.8e-7 m measured).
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
        self._stroke = platform.stroke_limits
        act = self.actuator
        self._M_A = np.array(act.M_A, dtype=float)
        self._C_A = np.array(act.C_A, dtype=float)
        self._b = np.array(act.viscous_friction, dtype=float)
        self._fc = np.array(act.coulomb_friction, dtype=float)
        # the force law's constants in one array for the compiled fast path: C_A, b, F_c, M_A, v_s
        self._force_par = np.array([self._C_A, self._b, self._fc, self._M_A, np.full(6, act.coulomb_velocity)])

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
        return Held(self.actuator.force(u), _workspace(self.platform, previous))

    def _acc(self, t: float, x: np.ndarray, valve_force: np.ndarray) -> tuple[np.ndarray, ClosedChainState]:
        st = self.platform.state(x[:6], x[6:12])
        lengths, ld, bias = st.leg_kinematics()
        extra, w = self._external_forces(t, lengths, ld)
        f = np.empty(6)  # K_sv sat(u) - C_A ld - F_fr(ld) - M_A Jdot qd (Eq. 20); the stroke is checked above
        _linear_leg_forces(valve_force, np.stack((lengths, ld, bias)), self._stroke, False, self._force_par, f)
        return st.accelerate(f + extra, self._M_A, w), st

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
        wrench = _NO_WRENCH if self.disturbance is None else self._wrench(t)
        if self.end_stops is None:  # one compiled call for Eq. 20's forces and Eq. 18's solve
            return self._held_fast(x, held, wrench, out, _linear_forward, (self._force_par, self._M_A))
        legs = _fill_kinematics(self.platform, work, x)
        f = np.empty(6)
        _linear_leg_forces(held.value, legs, self._stroke, False, self._force_par, f)
        f = self._with_end_stops(f, legs[0], legs[1])
        out[:6] = x[6:12]
        work.accelerate(f, self._M_A, wrench, out[6:])
        return out

    def leg_motion(self, t: float, x: np.ndarray, u: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``l, ld, ldd = J qdd + Jdot qd``."""
        qdd, st = self._acc(t, x, self.actuator.force(u))
        lengths, ld, _ = st.leg_kinematics()
        return lengths, ld, st.leg_acceleration(qdd)


@dataclass(frozen=True)
class HydraulicParameters:
    """Servo valve and cylinder of the reference platform (one set for all legs).

    Values are those of a 100 mm-bore / 56 mm-rod differential cylinder with a
    0.5 m stroke (ISO 6020/2 sizes) fed at 210 bar by a 100 Hz servo valve rated
    60 L/min at 70 bar total drop (35 bar per edge), the catalogue class of
    flight-simulator actuators. Effective bulk modulus 1.0 GPa (mineral oil
    1.4-1.7 GPa, lowered by hoses and entrained air, as usual in design studies).

    Attributes:
        supply_pressure: ``p_s`` [Pa], 50-350 bar.
        return_pressure: ``p_r`` [Pa], 0-10 bar, < supply.
        bulk_modulus: Effective bulk modulus ``beta`` [Pa], 0.2-2 GPa.
        bore_diameter: Piston diameter [m].
        rod_diameter: Rod diameter [m], < bore.
        dead_volume: Volume of each chamber at its end of stroke, lines included [m^3].
        rated_flow: Valve flow at full spool and ``rated_drop`` [m^3/s].
        rated_drop: Pressure drop across the valve (two edges) at ``rated_flow`` [Pa].
        valve_frequency: Spool natural frequency [Hz], 20-300 (the paper's valve: 100 Hz).
        valve_damping: Spool damping ratio, 0.3-1.5.
        leakage: Internal (cross-piston) leakage coefficient [m^3/(s Pa)].
        smoothing_pressure: Pressure below which the square-root law is rounded [Pa],
            so the flow is smooth at zero drop (integrators need it).

    The command that opens the spool fully is the actuator's ``u_max`` (one definition,
    :class:`~stewart_pin.model.actuator.HydraulicActuator`).
    """

    supply_pressure: float = 210e5
    return_pressure: float = 2e5
    bulk_modulus: float = 1.0e9
    bore_diameter: float = 0.100
    rod_diameter: float = 0.056
    dead_volume: float = 8.0e-4
    rated_flow: float = 60.0 / 60000.0
    rated_drop: float = 70e5
    valve_frequency: float = 100.0
    valve_damping: float = 0.7
    leakage: float = 2.0e-13
    smoothing_pressure: float = 1e5

    def __post_init__(self) -> None:
        """Validate every field (:class:`~stewart_pin.errors.ParameterError` with field, value and range)."""
        ranges = {
            "supply_pressure": (50e5, 350e5),
            "return_pressure": (0.0, 10e5),
            "bulk_modulus": (0.2e9, 2.0e9),
            "bore_diameter": (0.01, 0.5),
            "rod_diameter": (0.005, 0.45),
            "dead_volume": (1e-6, 1e-1),
            "rated_flow": (1e-6, 1e-1),
            "rated_drop": (1e5, 350e5),
            "valve_frequency": (20.0, 300.0),
            "valve_damping": (0.3, 1.5),
            "leakage": (0.0, 1e-9),
            "smoothing_pressure": (1e2, 1e6),
        }
        for name, (lo, hi) in ranges.items():
            check_number(self, name, getattr(self, name), lo, hi)
        if self.rod_diameter >= self.bore_diameter:
            raise ParameterError(
                self, "rod_diameter", self.rod_diameter, f"must be < bore_diameter = {self.bore_diameter!r} [m]"
            )
        if self.return_pressure >= self.supply_pressure:
            raise ParameterError(
                self,
                "return_pressure",
                self.return_pressure,
                f"must be < supply_pressure = {self.supply_pressure!r} [Pa]",
            )

    @property
    def area_cap(self) -> float:
        """Piston area on the cap side ``A_A`` [m^2]."""
        return math.pi * self.bore_diameter**2 / 4

    @property
    def area_rod(self) -> float:
        """Annulus area on the rod side ``A_B`` [m^2]."""
        return math.pi * (self.bore_diameter**2 - self.rod_diameter**2) / 4

    @property
    def flow_gain(self) -> float:
        """Orifice coefficient per edge ``K = Q_n / sqrt(dp_n / 2)`` [m^3/(s sqrt(Pa))]."""
        return self.rated_flow / math.sqrt(self.rated_drop / 2)


@numba.njit(cache=True, nogil=True)
def _linear_leg_forces(
    valve: np.ndarray, legs: np.ndarray, stroke: np.ndarray, check: bool, par: np.ndarray, out: np.ndarray
) -> int:  # pragma: no cover - compiled
    """Eq. 20's leg forces ``out = valve - C_A ld - F_fr(ld) - M_A Jdot qd`` [N] (:func:`seal_friction`).

    ``legs = [l, ld, Jdot qd]`` (3, 6); ``par`` rows: ``C_A``, ``b``, ``F_c``, ``M_A``, ``v_s``. With
    ``check``, first the stroke: returns the first leg outside it (``out`` is then not filled),
    else -1. Both of :class:`LinearPlant`'s paths use it.
    """
    if check:
        i = first_leg_outside(legs[0], stroke, 0.0)
        if i >= 0:
            return i
    v_s = par[4, 0]
    for i in range(6):
        ld = legs[1, i]
        out[i] = valve[i] - par[0, i] * ld - seal_friction(ld, par[1, i], par[2, i], v_s) - par[3, i] * legs[2, i]
    return -1


@numba.njit(cache=True, nogil=True)
def _hydraulic_rates(
    xv: np.ndarray,
    xvd: np.ndarray,
    pA: np.ndarray,
    pB: np.ndarray,
    lengths: np.ndarray,
    ld: np.ndarray,
    cmd: np.ndarray,
    stroke: np.ndarray,
    par: np.ndarray,
    out: np.ndarray,
) -> None:  # pragma: no cover - compiled
    """Valve, orifice and chamber equations of :class:`HydraulicPlant` for six legs, in place.

    ``par = [p_s, p_r, beta, A_A, A_B, V_0, K, w_v, zeta, C_l, p_smooth]``;
    ``out`` rows: spool rate, spool acceleration, ``dp_A``, ``dp_B``, cylinder force.
    """
    ps, pr, beta, AA, AB, V0, K, wv, zeta, Cl, pd = par
    pd2 = pd * pd
    for i in range(6):
        x = min(1.0, max(-1.0, xv[i]))
        if x >= 0.0:
            dA = ps - pA[i]
            dB = pB[i] - pr
        else:
            dA = pA[i] - pr
            dB = ps - pB[i]
        QA = K * x * dA / (dA * dA + pd2) ** 0.25
        QB = -K * x * dB / (dB * dB + pd2) ** 0.25
        VA = V0 + AA * max(lengths[i] - stroke[i, 0], 0.0)
        VB = V0 + AB * max(stroke[i, 1] - lengths[i], 0.0)
        leak = Cl * (pA[i] - pB[i])
        acc = wv * wv * (cmd[i] - xv[i]) - 2.0 * zeta * wv * xvd[i]
        rate = xvd[i]
        if (xv[i] >= 1.0 and rate > 0.0) or (xv[i] <= -1.0 and rate < 0.0):
            rate = 0.0
            if acc * xv[i] > 0.0:
                acc = 0.0
        out[0, i] = rate
        out[1, i] = acc
        out[2, i] = beta / VA * (QA - AA * ld[i] - leak)
        out[3, i] = beta / VB * (QB + AB * ld[i] + leak)
        out[4, i] = AA * pA[i] - AB * pB[i]


@numba.njit(cache=True, nogil=True)
def _hydraulic_fast(
    x: np.ndarray,
    legs: np.ndarray,
    cmd: np.ndarray,
    stroke: np.ndarray,
    check: bool,
    par: np.ndarray,
    force_par: np.ndarray,
    out: np.ndarray,
    f: np.ndarray,
) -> int:  # pragma: no cover - compiled
    """:func:`_hydraulic_rates` and the leg forces of :class:`HydraulicPlant` at state ``x``, after the stroke check.

    ``legs = [l, ld, Jdot qd]``; ``force_par`` rows: ``b``, ``F_c``, ``M_A``, ``v_s``. Writes the
    hydraulic rates into ``out[12:36]`` and ``f = A_A p_A - A_B p_B - F_fr(ld) - M_A Jdot qd``.
    Returns the first leg outside its stroke (with ``check``; nothing is written then), else -1.
    Both of :class:`HydraulicPlant`'s paths use it.
    """
    if check:
        i = first_leg_outside(legs[0], stroke, 0.0)
        if i >= 0:
            return i
    rates = np.empty((5, 6))
    _hydraulic_rates(x[12:18], x[18:24], x[24:30], x[30:36], legs[0], legs[1], cmd, stroke, par, rates)
    v_s = force_par[3, 0]
    for i in range(6):
        for r in range(4):
            out[12 + 6 * r + i] = rates[r, i]
        f[i] = (rates[4, i] - seal_friction(legs[1, i], force_par[0, i], force_par[1, i], v_s)) - force_par[
            2, i
        ] * legs[2, i]
    return -1


_NO_WRENCH = np.zeros(6)


@numba.njit(cache=True, nogil=True)
def _pose_rates(
    M: np.ndarray,
    h: np.ndarray,
    S: np.ndarray,
    rows: np.ndarray,
    support: np.ndarray,
    f: np.ndarray,
    leg_mass: np.ndarray,
    wrench: np.ndarray,
    x: np.ndarray,
    out: np.ndarray,
) -> None:  # pragma: no cover - compiled
    """``out[:6] = qd`` (from ``x``) and ``out[6:12] = qdd`` of Eq. 18 under the leg forces ``f``."""
    for j in range(6):
        out[j] = x[6 + j]
    solve_forward_dynamics(M, h, S, rows, support, f, leg_mass, wrench, out[6:12])


@numba.njit(cache=True, nogil=True)
def _linear_forward(
    M: np.ndarray,
    h: np.ndarray,
    S: np.ndarray,
    rows: np.ndarray,
    support: np.ndarray,
    valve: np.ndarray,
    legs: np.ndarray,
    stroke: np.ndarray,
    par: np.ndarray,
    leg_mass: np.ndarray,
    wrench: np.ndarray,
    x: np.ndarray,
    out: np.ndarray,
) -> int:  # pragma: no cover - compiled
    """:class:`LinearPlant`'s derivative ``out = [qd, qdd]`` (12) in one call.

    :func:`_linear_leg_forces` after the stroke check, then
    :func:`~stewart_pin.model.velocity_map.solve_forward_dynamics`.

    Returns the first leg outside its stroke (nothing is written then), else -1.
    """
    f = np.empty(6)
    i = _linear_leg_forces(valve, legs, stroke, True, par, f)
    if i >= 0:
        return i
    _pose_rates(M, h, S, rows, support, f, leg_mass, wrench, x, out)
    return -1


@numba.njit(cache=True, nogil=True)
def _hydraulic_forward(
    M: np.ndarray,
    h: np.ndarray,
    S: np.ndarray,
    rows: np.ndarray,
    support: np.ndarray,
    cmd: np.ndarray,
    legs: np.ndarray,
    stroke: np.ndarray,
    par: np.ndarray,
    force_par: np.ndarray,
    leg_mass: np.ndarray,
    wrench: np.ndarray,
    x: np.ndarray,
    out: np.ndarray,
) -> int:  # pragma: no cover - compiled
    """:class:`HydraulicPlant`'s derivative (36) in one call.

    :func:`_hydraulic_fast` after the stroke check, then
    :func:`~stewart_pin.model.velocity_map.solve_forward_dynamics`.

    Returns the first leg outside its stroke (nothing is written then), else -1.
    """
    f = np.empty(6)
    i = _hydraulic_fast(x, legs, cmd, stroke, True, par, force_par, out, f)
    if i >= 0:
        return i
    _pose_rates(M, h, S, rows, support, f, leg_mass, wrench, x, out)
    return -1


class HydraulicPlant(_PoseStatePlant):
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
    n_states = 36
    #: RK4 steps per 10 ms sample for 1e-6 m against a 10 kHz RK4 reference (12: 4.7e-7 m, 11:
    #: 6.6e-7 m, 10: 9.6e-7 m on 10 s of the benchmark motion): the oil columns (about 90 Hz,
    #: lightly damped) are stiff; the error falls as the fourth power of the step, and solving
    #: the spool exactly over the sample instead of integrating it changes none of it.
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
        self._stroke = platform.stroke_limits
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

    def applied_command(self, u: np.ndarray) -> np.ndarray:
        """``u`` clipped at ``+-u_max`` (the spool's full opening)."""
        return self.actuator.saturate(u)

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

    def hold(self, u: np.ndarray, previous: Held | None = None) -> Held:
        """The spool command ``sat(u) / u_max`` in [-1, 1] of a held command, shape (6,), with a workspace.

        ``previous``: as for :meth:`LinearPlant.hold`.
        """
        return Held(self.applied_command(u) / self.actuator.u_max, _workspace(self.platform, previous))

    def _parts(self, t: float, x: np.ndarray, cmd: np.ndarray) -> tuple[np.ndarray, np.ndarray, ClosedChainState]:
        st = self.platform.state(x[:6], x[6:12])
        lengths, ld, bias = st.leg_kinematics()
        extra, w = self._external_forces(t, lengths, ld)  # the stroke is checked here
        out, f = np.empty(36), np.empty(6)
        _hydraulic_fast(x, np.stack((lengths, ld, bias)), cmd, self._stroke, False, self._par, self._force_par, out, f)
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
        wrench = _NO_WRENCH if self.disturbance is None else self._wrench(t)
        if self.end_stops is None:  # one compiled call for the valve, the chambers, the leg forces and Eq. 18's solve
            return self._held_fast(x, held, wrench, out, _hydraulic_forward, (self._par, self._force_par, self._M_A))
        legs = _fill_kinematics(self.platform, work, x)
        f = np.empty(6)
        _hydraulic_fast(x, legs, held.value, self._stroke, False, self._par, self._force_par, out, f)
        f = self._with_end_stops(f, legs[0], legs[1])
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


class DecoupledLegPlant:
    """Six independent legs that obey the nominal model exactly: ``M ldd + C ld = K_sv sat(u) - d``.

    Not a Stewart platform: the known linear system for checking identification
    and control laws against (Eq. 22 with ``Psi = d``, a constant or
    time-varying force per leg). The pose is recovered by forward kinematics
    for the records only.

    Args:
        platform: Supplies the kinematics (stroke, forward kinematics).
        M: Leg masses [kg], (6,) or scalar.
        C: Leg damping [N s/m].
        K_sv: Spool constants [N/V].
        u_max: Command saturation [V] (default: the actuator's, :class:`~stewart_pin.model.actuator.HydraulicActuator`).
        perturbation: ``d(t, l, ld)`` [N] (shape (6,)), or ``None``.
    """

    name = "decoupled-legs"
    n_states = 12
    rk4_steps_per_sample = 4

    def __init__(
        self,
        platform: StewartPlatform,
        M: float | np.ndarray,
        C: float | np.ndarray,
        K_sv: float | np.ndarray,
        u_max: float = HydraulicActuator.u_max,
        perturbation: Callable[[float, np.ndarray, np.ndarray], np.ndarray] | None = None,
    ) -> None:
        """Store the parameters (broadcast to six legs)."""
        self.platform = platform
        self.M = check_per_leg(self, "M", M, 0.0, strict=True, unit="kg")
        self.C = check_per_leg(self, "C", C, 0.0, strict=False, unit="N s/m")
        self.K_sv = check_per_leg(self, "K_sv", K_sv, 0.0, strict=True, unit="N/V")
        self.u_max = float(u_max)
        self.perturbation = perturbation
        self._q_guess: np.ndarray | None = None

    def initial_state(self, q0: np.ndarray) -> np.ndarray:
        """Rest at the leg lengths of pose ``q0``."""
        return np.concatenate([self.platform.leg_lengths(np.asarray(q0, dtype=float)), np.zeros(6)])

    def applied_command(self, u: np.ndarray) -> np.ndarray:
        """``u`` clipped at ``+-u_max``."""
        return np.clip(u, -self.u_max, self.u_max)

    def hold(self, u: np.ndarray) -> np.ndarray:
        """The valve force ``K_sv sat(u)`` [N] of a held command, shape (6,)."""
        return self.K_sv * self.applied_command(u)

    def _ldd(self, t: float, x: np.ndarray, valve_force: np.ndarray) -> np.ndarray:
        lengths, ld = x[:6], x[6:]
        d = 0.0 if self.perturbation is None else self.perturbation(t, lengths, ld)
        return (valve_force - self.C * ld - d) / self.M

    def derivative(self, t: float, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """``[ld, ldd]`` under the command ``u`` [V]."""
        return self.held_derivative(t, x, self.hold(u))

    def held_derivative(self, t: float, x: np.ndarray, held: np.ndarray) -> np.ndarray:
        """``[ld, ldd]`` under the valve force ``held = hold(u)``."""
        return np.concatenate([x[6:], self._ldd(t, x, held)])

    def leg_motion(self, t: float, x: np.ndarray, u: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``l, ld, ldd``."""
        return x[:6].copy(), x[6:].copy(), self._ldd(t, x, self.hold(u))

    def legs(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The state itself."""
        return x[:6].copy(), x[6:].copy()

    def pose(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Pose by forward kinematics (warm-started), and ``J^-1 ld``."""
        q = self.platform.forward_kinematics(x[:6], self._q_guess)
        self._q_guess = q
        return q, np.linalg.solve(self.platform.leg_jacobian(q), x[6:])
