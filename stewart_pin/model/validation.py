"""Identity checks of the closed-chain model: what ``stewart-pin decompose`` reports.

Each check returns the worst residual over sampled workspace states and the
tolerance it must meet, with the reason for that tolerance:

- reduced forward dynamics vs ``pinocchio.constraintDynamics`` on the full tree
  with six 3-D loop constraints (round-off: 1e-10 relative);
- ``J`` and ``Jdot`` vs central finite differences (truncation + round-off of a
  1e-6 step: 1e-6 relative);
- ``Mdot - 2C`` skew in task and cylinder space, ``Mdot`` by central
  differences (finite-difference limited: 1e-6 relative);
- Eq. 19 (``M~ ldd + C~ ld + G~ = f``) and the Eq. 22 decomposition identity
  (round-off: 1e-9 relative). These two are definitions: both sides come from the same
  equations, so they check the bookkeeping and cannot fail on an error in the equations;
  the others, and :func:`independent_perturbation` against a run's recorded ``Psi``, are
  evidence: independent computations that a bug in either would set apart.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from .actuator import HydraulicActuator
from .nominal import NominalModel, PerturbationDecomposition, decompose_perturbation, perturbation_from_input
from .platform import StewartPlatform

__all__ = [
    "rig_scale",
    "IdentityCheck",
    "sample_states",
    "constraint_dynamics",
    "independent_perturbation",
    "check_identities",
    "standard_motion",
    "perturbation_budget",
]


@dataclass(frozen=True)
class IdentityCheck:
    """Worst residual of one identity over the sampled states.

    Attributes:
        name: The identity.
        worst: Its worst residual (relative, see ``reason``).
        tolerance: What it must meet.
        reason: Why the tolerance is what it is.
        kind: ``"evidence"``: two independent computations agree (a bug in either fails
            it); ``"definition"``: both sides come from the same equations (it checks the
            bookkeeping, and cannot catch an error in the equations themselves).
    """

    name: str
    worst: float
    tolerance: float
    reason: str
    kind: str = "evidence"

    @property
    def passed(self) -> bool:
        """Whether the worst residual meets the tolerance."""
        return bool(self.worst <= self.tolerance)


def _rel(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.max(np.abs(a - b)) / max(np.max(np.abs(b)), 1e-300))


def sample_states(
    platform: StewartPlatform,
    rng: np.random.Generator,
    n: int,
    translation: float | None = None,
    rotation: float = np.radians(15.0),
    speed: float | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Random workspace states by rejection sampling around the home pose.

    Args:
        platform: The platform.
        rng: Random generator.
        n: Number of states.
        translation: Half-range of each position offset [m] (default: 0.15 m times :func:`rig_scale`).
        rotation: Half-range of each angle [rad].
        speed: Scale of the random velocities [m/s, rad/s] (default: 0.3 times :func:`rig_scale`).

    Returns:
        Poses (n, 6) that pass every workspace limit, and velocities (n, 6).

    """
    scale = rig_scale(platform)
    translation = 0.15 * scale if translation is None else translation
    speed = 0.3 * scale if speed is None else speed
    span = np.array([translation] * 3 + [rotation] * 3)
    out: list[np.ndarray] = []
    while sum(len(o) for o in out) < n:
        cand = platform.home_pose + rng.uniform(-1, 1, size=(4 * n, 6)) * span
        out.append(cand[platform.kinematics.workspace_mask(cand)])
    q = np.concatenate(out)[:n]
    return q, rng.normal(scale=speed, size=(n, 6))


def constraint_dynamics(
    platform: StewartPlatform, q: np.ndarray, qd: np.ndarray, f: np.ndarray, model: pin.Model | None = None
) -> np.ndarray:
    """Tree accelerations from ``pinocchio.constraintDynamics`` with the six loop constraints, shape (nv,).

    ``f`` [N] acts on the six prismatic joints; ``model``: the tree to use (default: the
    platform's own; a copy with, say, an armature on the prismatic joints).
    """
    model = platform.model if model is None else model
    data = model.createData()
    cms = pin.StdVec_RigidConstraintModel()
    for k in range(6):
        cms.append(
            pin.RigidConstraintModel(
                pin.ContactType.CONTACT_3D,
                model,
                int(platform.dynamics.rod_joint_ids[k]),
                pin.SE3.Identity(),
                platform.dynamics.platform_joint_id,
                pin.SE3(np.eye(3), platform.kinematics.platform_joints[k].copy()),
                pin.ReferenceFrame.LOCAL,
            )
        )
    cds = pin.StdVec_RigidConstraintData()
    for cm in cms:
        cds.append(cm.createData())
    pin.initConstraintDynamics(model, data, cms, cds)
    ts = platform.tree_state(q, qd)
    tau = np.zeros(model.nv)
    tau[platform.dynamics.prismatic_rows] = f
    prox = pin.ProximalSettings(1e-14, 1e-12, 100)
    assert ts.Qd is not None
    return np.array(pin.constraintDynamics(model, data, ts.Q[0], ts.Qd[0], tau, cms, cds, prox))


def check_identities(
    platform: StewartPlatform,
    actuator: HydraulicActuator,
    nominal: NominalModel,
    n: int = 50,
    seed: int = 0,
) -> list[IdentityCheck]:
    """Run every identity over ``n`` random workspace states (seeded)."""
    rng = np.random.default_rng(seed)
    qs, qds = sample_states(platform, rng, n)
    worst = {k: 0.0 for k in ("cd", "J", "Jdot", "skew_task", "skew_cyl", "eq19", "eq22")}
    h = 1e-6
    for q, qd in zip(qs, qds):
        f = rng.normal(scale=2000.0, size=6) + 1000.0
        qdd = platform.forward_dynamics(q, qd, f)
        ts = platform.tree_state(q, qd)
        assert ts.Sdot is not None
        worst["cd"] = max(worst["cd"], _rel(ts.S[0] @ qdd + ts.Sdot[0] @ qd, constraint_dynamics(platform, q, qd, f)))
        J = platform.leg_jacobian(q)
        Jfd = np.column_stack(
            [(platform.leg_lengths(q + h * e) - platform.leg_lengths(q - h * e)) / (2 * h) for e in np.eye(6)]
        )
        worst["J"] = max(worst["J"], _rel(J, Jfd))
        Jd = platform.leg_jacobian_dot(q, qd)
        Jdfd = (platform.leg_jacobian(q + h * qd) - platform.leg_jacobian(q - h * qd)) / (2 * h)
        worst["Jdot"] = max(worst["Jdot"], _rel(Jd, Jdfd))
        tsd = platform.task_space_dynamics(q, qd)
        Mdot = (platform.task_space_dynamics(q + h * qd, qd).M - platform.task_space_dynamics(q - h * qd, qd).M) / (
            2 * h
        )
        N = Mdot - 2 * tsd.C
        worst["skew_task"] = max(worst["skew_task"], float(np.max(np.abs(N + N.T)) / np.max(np.abs(Mdot))))
        cyl = platform.cylinder_space_dynamics(q, qd)
        Mcd = (
            platform.cylinder_space_dynamics(q + h * qd, qd).M - platform.cylinder_space_dynamics(q - h * qd, qd).M
        ) / (2 * h)
        Nc = Mcd - 2 * cyl.C
        worst["skew_cyl"] = max(worst["skew_cyl"], float(np.max(np.abs(Nc + Nc.T)) / np.max(np.abs(Mcd))))
        ld = J @ qd
        ldd = J @ qdd + Jd @ qd
        worst["eq19"] = max(worst["eq19"], _rel(cyl.M @ ldd + cyl.C @ ld + cyl.G, f))
        total = actuator.total_dynamics(cyl)
        u = rng.uniform(-actuator.u_max, actuator.u_max, size=6)
        ldd_t = total.leg_acceleration(actuator, u, ld)
        parts = decompose_perturbation(total, actuator, nominal, u, ld, ldd_t)
        psi = perturbation_from_input(nominal, actuator.saturate(u), ld, ldd_t)
        worst["eq22"] = max(worst["eq22"], _rel(parts.total, psi))
    return [
        IdentityCheck("reduced dynamics = pinocchio.constraintDynamics", worst["cd"], 1e-10, "round-off"),
        IdentityCheck("J = central finite differences", worst["J"], 1e-6, "1e-6 step truncation"),
        IdentityCheck("Jdot = central finite differences", worst["Jdot"], 1e-6, "1e-6 step truncation"),
        IdentityCheck("Mdot_P - 2 C_P skew (task space)", worst["skew_task"], 1e-6, "finite-difference Mdot"),
        IdentityCheck("Mdot~ - 2 C~ skew (cylinder space)", worst["skew_cyl"], 1e-6, "finite-difference Mdot"),
        IdentityCheck("Eq. 19: M~ ldd + C~ ld + G~ = f", worst["eq19"], 1e-9, "round-off", "definition"),
        IdentityCheck(
            "Eq. 22: K_sv u - M_TL ldd - C_TL ld = sum of parts", worst["eq22"], 1e-9, "round-off", "definition"
        ),
    ]


def independent_perturbation(
    platform: StewartPlatform,
    actuator: HydraulicActuator,
    nominal: NominalModel,
    q: np.ndarray,
    qd: np.ndarray,
    u_applied: np.ndarray,
) -> np.ndarray:
    """``Psi`` [N] at recorded states, computed without the simulator's force law or reduced dynamics, shape (N, 6).

    Eq. 20 written out from the actuator's fields: each prismatic joint of the open tree
    carries the oil-column mass ``M_A`` as its armature and the force
    ``K_sv u - C_A ld - b ld - F_c tanh(ld / v_s)``; ``pinocchio.constraintDynamics`` with the
    six loop closures gives the tree's accelerations, whose prismatic rows are ``ldd``; and
    ``Psi = K_sv,nom u - M_TL ldd - C_TL ld`` from the nominal model's fields (Eq. 22). The
    only code shared with a simulation is the map from the pose state to the tree's
    coordinates (:meth:`StewartPlatform.tree_state`), which the ``constraintDynamics``
    identity of :func:`check_identities` checks.

    Args:
        platform: The true platform (its payload).
        actuator: The true actuator (``K_sv`` and friction as the plant has them).
        nominal: The nominal model the perturbation is defined against.
        q: Poses [m, rad], shape (N, 6).
        qd: Pose rates [m/s, rad/s], shape (N, 6).
        u_applied: Valve commands after saturation [V], shape (N, 6).
    """
    q, qd, u_applied = (np.atleast_2d(np.asarray(a, dtype=float)) for a in (q, qd, u_applied))
    model = pin.Model(platform.model)
    rows = platform.dynamics.prismatic_rows
    arm = model.armature.copy()
    arm[rows] = np.broadcast_to(np.asarray(actuator.M_A, dtype=float), (6,))
    model.armature = arm
    K_sv, C_A = (np.broadcast_to(np.asarray(v, dtype=float), (6,)) for v in (actuator.K_sv, actuator.C_A))
    b, fc = (
        np.broadcast_to(np.asarray(v, dtype=float), (6,))
        for v in (actuator.viscous_friction, actuator.coulomb_friction)
    )
    out = np.empty_like(q)
    for k in range(len(q)):
        ts = platform.tree_state(q[k], qd[k])
        assert ts.Qd is not None
        ld = ts.Qd[0][rows]
        force = K_sv * u_applied[k] - C_A * ld - b * ld - fc * np.tanh(ld / actuator.coulomb_velocity)
        ldd = constraint_dynamics(platform, q[k], qd[k], force, model)[rows]
        out[k] = nominal.K_sv * u_applied[k] - nominal.M_TL * ldd - nominal.C_TL * ld
    return out


def rig_scale(platform: StewartPlatform) -> float:
    """The rig's size relative to the reference: its mean stroke over the reference's 0.5 m."""
    stroke = platform.stroke_limits
    return float(np.mean(stroke[:, 1] - stroke[:, 0]) / 0.5)


def standard_motion(platform: StewartPlatform, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A smooth multi-axis motion cue about home, its translations scaled with the rig (:func:`rig_scale`).

    On the reference rig: 50 mm heave at 0.5 Hz, 5 deg pitch at 0.3 Hz, 30 mm surge at 0.4 Hz,
    3 deg roll at 0.6 Hz.

    Returns:
        ``q, qd, qdd`` of shape (len(t), 6).
    """
    s = rig_scale(platform)
    amp = np.array([0.03 * s, 0.0, 0.05 * s, np.radians(3.0), np.radians(5.0), 0.0])
    freq = np.array([0.4, 0.5, 0.5, 0.6, 0.3, 0.5])
    w = 2 * np.pi * freq
    arg = np.outer(t, w)
    q = platform.home_pose + amp * np.sin(arg)
    qd = amp * w * np.cos(arg)
    qdd = -amp * w * w * np.sin(arg)
    return q, qd, qdd


def perturbation_budget(
    platform: StewartPlatform,
    actuator: HydraulicActuator,
    nominal: NominalModel,
    duration: float = 10.0,
    samples: int = 500,
) -> dict[str, float]:
    """RMS of each part of ``Psi`` over :func:`standard_motion`, relative to the RMS nominal force.

    The nominal force is ``M_TL ldd + C_TL ld``; the valve command is the one
    that makes the true plant (Eq. 21) follow the motion exactly.

    Returns:
        Part name -> RMS(part) / RMS(nominal), plus ``"total"``, ``"nominal_rms_N"`` and
        ``"poses_outside_workspace"`` (how many of the motion's poses leave the workspace; the
        motion is scaled with the rig, so on a sensible rig none).

    """
    t = np.linspace(0.0, duration, samples)
    qs, qds, qdds = standard_motion(platform, t)
    outside = int(np.sum(~platform.kinematics.workspace_mask(qs)))
    parts: dict[str, list[np.ndarray]] = {p: [] for p in PerturbationDecomposition.PARTS}
    nominal_force: list[np.ndarray] = []
    total_psi: list[np.ndarray] = []
    for q, qd, qdd in zip(qs, qds, qdds):
        cyl = platform.cylinder_space_dynamics(q, qd)
        total = actuator.total_dynamics(cyl)
        ld = cyl.J @ qd
        ldd = cyl.J @ qdd + platform.leg_jacobian_dot(q, qd) @ qd
        need = total.M_T @ ldd + total.C_T @ ld + total.G_T + actuator.friction(ld)
        u = need / actuator.K_sv
        d = decompose_perturbation(total, actuator, nominal, u, ld, ldd)
        for p in parts:
            parts[p].append(getattr(d, p))
        nominal_force.append(nominal.M_TL * ldd + nominal.C_TL * ld)
        total_psi.append(d.total)
    ref = float(np.sqrt(np.mean(np.square(nominal_force))))
    out = {p: float(np.sqrt(np.mean(np.square(v)))) / ref for p, v in parts.items()}
    out["total"] = float(np.sqrt(np.mean(np.square(total_psi)))) / ref
    out["nominal_rms_N"] = ref
    out["poses_outside_workspace"] = outside
    return out
