"""The plants' compiled force laws: each equation once, used by both paths of its plant.

:func:`linear_leg_forces` is Eq. 20's leg force; :func:`hydraulic_rates` the valve, orifice and
chamber equations of the hydraulic leg; :func:`linear_forward` and :func:`hydraulic_forward`
each a plant's whole derivative after Pinocchio's terms (force law, then Eq. 18's solve,
:func:`~stewart_pin.model.velocity_map.solve_forward_dynamics`), in one compiled call; their
``*_batch`` forms and :func:`batch_kinematics`, :func:`batch_stage`, :func:`batch_update` do the
same for every active run of a batch (:mod:`~stewart_pin.simulation.batch`) in one call, and
:func:`batch_leg_acceleration` the leg accelerations its recorded ``Psi`` needs.
"""

from __future__ import annotations

import numba
import numpy as np

from ...jit import float_pointer, stack_matrix, stack_vector
from ...jit import kernel as _jit
from ...model.actuator import seal_friction
from ...model.kinematics import first_leg_outside
from ...model.velocity_map import leg_acceleration_kernel, packed_state_kernel, solve_forward_dynamics

__all__ = [
    "linear_leg_forces",
    "hydraulic_rates",
    "hydraulic_leg_forces",
    "pose_rates",
    "linear_forward",
    "hydraulic_forward",
    "batch_kinematics",
    "batch_leg_acceleration",
    "linear_forward_batch",
    "hydraulic_forward_batch",
    "batch_stage",
    "batch_update",
]


@_jit
def linear_leg_forces(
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


@_jit
def hydraulic_rates(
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


@_jit
def hydraulic_leg_forces(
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
    """:func:`hydraulic_rates` and the leg forces of :class:`HydraulicPlant` at state ``x``, after the stroke check.

    ``legs = [l, ld, Jdot qd]``; ``force_par`` rows: ``b``, ``F_c``, ``M_A``, ``v_s``. Writes the
    hydraulic rates into ``out[12:36]`` and ``f = A_A p_A - A_B p_B - F_fr(ld) - M_A Jdot qd``.
    Returns the first leg outside its stroke (with ``check``; nothing is written then), else -1.
    Both of :class:`HydraulicPlant`'s paths use it.
    """
    if check:
        i = first_leg_outside(legs[0], stroke, 0.0)
        if i >= 0:
            return i
    rates = stack_matrix(5, 6)
    hydraulic_rates(x[12:18], x[18:24], x[24:30], x[30:36], legs[0], legs[1], cmd, stroke, par, rates)
    v_s = force_par[3, 0]
    for i in range(6):
        for r in range(4):
            out[12 + 6 * r + i] = rates[r, i]
        f[i] = (rates[4, i] - seal_friction(legs[1, i], force_par[0, i], force_par[1, i], v_s)) - force_par[
            2, i
        ] * legs[2, i]
    return -1


@_jit
def pose_rates(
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


@_jit
def linear_forward(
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

    :func:`linear_leg_forces` after the stroke check, then
    :func:`~stewart_pin.model.velocity_map.solve_forward_dynamics`.

    Returns the first leg outside its stroke (nothing is written then), else -1.
    """
    f = stack_vector(6)
    i = linear_leg_forces(valve, legs, stroke, True, par, f)
    if i >= 0:
        return i
    pose_rates(M, h, S, rows, support, f, leg_mass, wrench, x, out)
    return -1


@_jit
def hydraulic_forward(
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

    :func:`hydraulic_leg_forces` after the stroke check, then
    :func:`~stewart_pin.model.velocity_map.solve_forward_dynamics`.

    Returns the first leg outside its stroke (nothing is written then), else -1.
    """
    f = stack_vector(6)
    i = hydraulic_leg_forces(x, legs, cmd, stroke, True, par, force_par, out, f)
    if i >= 0:
        return i
    pose_rates(M, h, S, rows, support, f, leg_mass, wrench, x, out)
    return -1


# ------------------------------------------------------------------ batch forms: many runs per call
# Each loops over the active runs ``idx`` of a batch and calls, per run, the same compiled kernel the
# single-run path calls, on the same numbers: a run's derivative in a batch equals its own bit for bit.
# ``work`` holds each run's packed tree state (EvaluationWorkspace's layout: Q, Qd, S, Sdot, bias, legs).


@_jit
def batch_kinematics(
    idx: np.ndarray, X: np.ndarray, floats: np.ndarray, ints: np.ndarray, work: np.ndarray, ok: np.ndarray
) -> int:  # pragma: no cover - compiled
    """The tree state of each run ``i`` in ``idx`` at ``X[i]`` into ``work[i]``; ``ok[i]`` whether it was finite.

    Returns:
        How many runs were not finite (0: no ``ok`` to read).
    """
    bad = 0
    for j in range(idx.shape[0]):
        i = idx[j]
        ok[i] = packed_state_kernel(X[i], floats[i], ints[i], work[i])
        if not ok[i]:
            bad += 1
    return bad


@_jit
def batch_leg_acceleration(
    idx: np.ndarray, work: np.ndarray, nq: int, nv: int, rows: np.ndarray, xdot: np.ndarray, out: np.ndarray
) -> None:  # pragma: no cover - compiled
    """``out[i] = J qdd + Jdot qd`` [m/s^2] of each run ``i`` in ``idx``, ``qdd = xdot[i, 6:12]``, on its tree state in ``work[i]``.

    The same kernel as the single run's (:func:`~stewart_pin.model.velocity_map.leg_acceleration_kernel`).
    """
    for j in range(idx.shape[0]):
        i = idx[j]
        S = work[i, nq + nv : nq + 7 * nv].reshape(nv, 6)
        leg_acceleration_kernel(S, rows, work[i, -6:], xdot[i, 6:12], out[i])


@_jit
def linear_forward_batch(
    idx: np.ndarray,
    M: np.ndarray,
    h: np.ndarray,
    work: np.ndarray,
    nq: int,
    nv: int,
    rows: np.ndarray,
    support: np.ndarray,
    valve: np.ndarray,
    stroke: np.ndarray,
    par: np.ndarray,
    leg_mass: np.ndarray,
    wrench: np.ndarray,
    X: np.ndarray,
    out: np.ndarray,
    status: np.ndarray,
) -> int:  # pragma: no cover - compiled
    """:func:`linear_forward` for each run ``i`` in ``idx``: ``out[i]``, and ``status[i]`` its return (-1: inside the stroke).

    ``M[i]`` and ``h[i]`` are the addresses of run ``i``'s tree mass matrix (``nv`` x ``nv``,
    column-major) and bias (``nv``) in its own Pinocchio ``Data``
    (:func:`~stewart_pin.jit.data_address`), read in place.

    Returns:
        How many runs are outside their stroke (0: no ``status`` to read).
    """
    outside = 0
    for j in range(idx.shape[0]):
        i = idx[j]
        w = work[i]
        # column-major, as Pinocchio keeps it (mypy sees the intrinsic's typing function, not the call)
        Mi = numba.carray(float_pointer(M[i]), (nv, nv)).T  # type: ignore[call-arg]
        hi = numba.carray(float_pointer(h[i]), (nv,))  # type: ignore[call-arg]
        S = w[nq + nv : nq + 7 * nv].reshape((nv, 6))
        legs = w[w.shape[0] - 18 :].reshape((3, 6))
        status[i] = linear_forward(
            Mi, hi, S, rows, support, valve[i], legs, stroke[i], par[i], leg_mass[i], wrench, X[i], out[i]
        )
        if status[i] >= 0:
            outside += 1
    return outside


@_jit
def hydraulic_forward_batch(
    idx: np.ndarray,
    M: np.ndarray,
    h: np.ndarray,
    work: np.ndarray,
    nq: int,
    nv: int,
    rows: np.ndarray,
    support: np.ndarray,
    cmd: np.ndarray,
    stroke: np.ndarray,
    par: np.ndarray,
    force_par: np.ndarray,
    leg_mass: np.ndarray,
    wrench: np.ndarray,
    X: np.ndarray,
    out: np.ndarray,
    status: np.ndarray,
) -> int:  # pragma: no cover - compiled
    """:func:`hydraulic_forward` for each run ``i`` in ``idx`` (as :func:`linear_forward_batch`, ``M``, ``h`` and its return too)."""
    outside = 0
    for j in range(idx.shape[0]):
        i = idx[j]
        w = work[i]
        # column-major, as Pinocchio keeps it (mypy sees the intrinsic's typing function, not the call)
        Mi = numba.carray(float_pointer(M[i]), (nv, nv)).T  # type: ignore[call-arg]
        hi = numba.carray(float_pointer(h[i]), (nv,))  # type: ignore[call-arg]
        S = w[nq + nv : nq + 7 * nv].reshape((nv, 6))
        legs = w[w.shape[0] - 18 :].reshape((3, 6))
        status[i] = hydraulic_forward(
            Mi, hi, S, rows, support, cmd[i], legs, stroke[i], par[i], force_par[i], leg_mass[i], wrench, X[i],
            out[i],
        )  # fmt: skip
        if status[i] >= 0:
            outside += 1
    return outside


@_jit
def batch_stage(idx: np.ndarray, X: np.ndarray, a: float, K: np.ndarray, out: np.ndarray) -> None:  # pragma: no cover
    """``out[i] = X[i] + a K[i]`` for each run in ``idx``: the single path's ``rk4_stage``, element by element."""
    for j in range(idx.shape[0]):
        i = idx[j]
        for m in range(X.shape[1]):
            out[i, m] = X[i, m] + a * K[i, m]


@_jit
def batch_update(
    idx: np.ndarray, X: np.ndarray, h6: float, K1: np.ndarray, K2: np.ndarray, K3: np.ndarray, K4: np.ndarray
) -> None:  # pragma: no cover - compiled
    """``X[i] += h/6 (k1 + 2 (k2 + k3) + k4)`` in place for each run in ``idx``, in the single path's order."""
    for j in range(idx.shape[0]):
        i = idx[j]
        for m in range(X.shape[1]):
            X[i, m] = X[i, m] + h6 * (K1[i, m] + 2.0 * (K2[i, m] + K3[i, m]) + K4[i, m])
