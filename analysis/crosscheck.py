"""A scenario run again on MuJoCo, from the package's own MJCF, and the difference reported.

``crosscheck(scenario)`` runs a controller on the package's linear plant (Eq. 20 on the exact
closed-chain rigid body, Eq. 18-21), then the same controller, the same reference and the same
sensor on MuJoCo: MuJoCo builds its own model from :func:`~stewart_pin.model.mjcf.urdf_to_mjcf`'s
file, closes the six loops with its own soft ``connect`` constraints and integrates its own
dynamics. Only Eq. 20's leg force law is shared: ``K_sv sat(u) - C_A ld - F_fr(ld)`` is applied
to each slide joint at every RK4 stage (a control callback), and the cylinder's moving mass
``M_A`` is the slide joints' armature, which adds ``M_A ldd`` as Eq. 20's ``M_A`` term does.

Closed loop (the default), each engine's controller sees its own engine's leg lengths; open loop
replays the package's recorded commands on MuJoCo. A chattering controller (conventional SMC)
amplifies any difference, so the default controller is the smooth ``pid``.

What is reported: the largest difference of the leg lengths [m] and of the pose [m, rad] over
the run, MuJoCo's largest constraint violation [m] and the ``solref``/``solimp``/time step used.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from stewart_pin.errors import InputError, StewartError
from stewart_pin.model.mjcf import mjcf_to_urdf, urdf_to_mjcf
from stewart_pin.model.rotations import matrix_to_rpy, rpy_to_matrix
from stewart_pin.model.urdf_writer import generate_urdf
from stewart_pin.simulation import Sensor
from stewart_pin.simulation.results import SimulationResult
from stewart_pin.simulation.trajectory import LegReference

from .design import designed_options
from .runs import Setup, build, make_controller, registry, run
from .scenario import Scenario

__all__ = ["CrossCheck", "CrossCheckError", "crosscheck", "mujoco_model_text", "SOLREF", "SOLIMP"]

#: MuJoCo's constraint softness: time constant 2 ms, damping ratio 1 (MuJoCo's default 20 ms lets
#: a loaded platform sag by several millimetres).
SOLREF = (0.002, 1.0)
#: Impedance 0.9999 at every violation (MuJoCo's default 0.9-0.95).
SOLIMP = (0.9999, 0.9999, 0.001, 0.5, 2.0)
#: MuJoCo's RK4 steps per control period: 1 ms at the paper's 10 ms, half the constraints' time constant.
DEFAULT_SUBSTEPS = 10


class CrossCheckError(StewartError):
    """A cross-engine check that cannot run (MuJoCo missing, a plant it does not model)."""


@dataclass(frozen=True, eq=False)
class CrossCheck:
    """The difference between one run on the package and the same run on MuJoCo.

    Attributes:
        scenario: The scenario's name.
        controller: The controller's registered name (``"open loop"`` for the replayed commands).
        loop: ``"closed"`` or ``"open"``.
        t: Sample times [s], shape (n,).
        package: The package's run.
        mujoco_lengths: MuJoCo's leg lengths [m], shape (n, 6).
        mujoco_pose: MuJoCo's platform pose (position [m], roll-pitch-yaw [rad]), shape (n, 6).
        violation: MuJoCo's largest equality-constraint violation at each sample [m], shape (n,).
        timestep: MuJoCo's time step [s].
        solref: MuJoCo's ``solref`` of the loop closures.
        solimp: MuJoCo's ``solimp`` of the loop closures.
        mujoco_version: ``mujoco.__version__``.
        wall_time_s: MuJoCo's run time [s].
    """

    scenario: str
    controller: str
    loop: str
    t: np.ndarray
    package: SimulationResult
    mujoco_lengths: np.ndarray
    mujoco_pose: np.ndarray
    violation: np.ndarray
    timestep: float
    solref: tuple[float, ...]
    solimp: tuple[float, ...]
    mujoco_version: str
    wall_time_s: float
    meta: dict[str, Any] = field(default_factory=dict)

    @property
    def length_difference(self) -> float:
        """The largest ``|l_MuJoCo - l_package|`` over the run and the legs [m]."""
        return float(np.max(np.abs(self.mujoco_lengths - self.package.l[: len(self.t)])))

    @property
    def position_difference(self) -> float:
        """The largest platform position difference [m]."""
        return float(np.max(np.abs(self.mujoco_pose[:, :3] - self.package.q[: len(self.t), :3])))

    @property
    def angle_difference(self) -> float:
        """The largest roll, pitch or yaw difference [rad]."""
        return float(np.max(np.abs(self.mujoco_pose[:, 3:] - self.package.q[: len(self.t), 3:])))

    @property
    def leg_motion(self) -> float:
        """The package's RMS leg motion about its mean [m]: the scale the difference is read against."""
        lengths = self.package.l[: len(self.t)]
        return float(np.sqrt(np.mean((lengths - lengths.mean(axis=0)) ** 2)))

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready figures."""
        return {
            "scenario": self.scenario,
            "controller": self.controller,
            "loop": self.loop,
            "duration": float(self.t[-1] - self.t[0]) if len(self.t) else 0.0,
            "samples": len(self.t),
            "length_difference_m": self.length_difference,
            "position_difference_m": self.position_difference,
            "angle_difference_rad": self.angle_difference,
            "rms_leg_motion_m": self.leg_motion,
            "max_constraint_violation_m": float(self.violation.max()),
            "mujoco_timestep_s": self.timestep,
            "solref": list(self.solref),
            "solimp": list(self.solimp),
            "mujoco_version": self.mujoco_version,
            "mujoco_wall_time_s": self.wall_time_s,
            **self.meta,
        }

    def text(self) -> str:
        """A few lines for the terminal."""
        d = self.to_dict()
        return "\n".join(
            [
                f"crosscheck of {self.scenario!r} ({self.loop} loop, {self.controller}) on MuJoCo {self.mujoco_version}, "
                f"{d['samples']} samples:",
                f"  leg lengths differ by at most {d['length_difference_m']:.3e} m "
                f"(the RMS leg motion is {d['rms_leg_motion_m']:.3e} m)",
                f"  platform position by {d['position_difference_m']:.3e} m, angles by {d['angle_difference_rad']:.3e} rad",
                f"  MuJoCo's loop closures: violation at most {d['max_constraint_violation_m']:.3e} m, "
                f"solref {tuple(self.solref)}, solimp {tuple(self.solimp)}, RK4 step {self.timestep:.3g} s",
            ]
        )

    def __repr__(self) -> str:
        """One line."""
        return (
            f"CrossCheck({self.scenario!r}, {self.loop} loop, {self.controller}: legs within "
            f"{self.length_difference:.2e} m, violation {float(self.violation.max()):.1e} m)"
        )


def _mujoco() -> Any:
    try:
        import mujoco
    except ImportError as exc:  # an optional extra
        raise CrossCheckError("crosscheck needs MuJoCo: pip install 'stewart-pin[mujoco]'") from exc
    return mujoco


def mujoco_model_text(setup: Setup) -> str:
    """MJCF of the run's true platform (its payload included), in MuJoCo's layout, assembled at home."""
    rig, platform = setup.rig, setup.platform
    if rig.geometry is not None:
        g = (
            rig.geometry
            if setup.scenario.payload_mass is None
            else replace(rig.geometry, payload_mass=setup.scenario.payload_mass)
        )
        text = generate_urdf(g)
    elif rig.urdf is not None:
        text = Path(rig.urdf).read_text()
    else:
        text = mjcf_to_urdf(Path(rig.mjcf))  # type: ignore[arg-type]
    home = platform.home_pose
    return urdf_to_mjcf(text, platform.leg_lengths(home), home)


class _Engine:
    """MuJoCo's model of the run and Eq. 20's forces on its slide joints."""

    def __init__(self, mujoco: Any, setup: Setup, substeps: int) -> None:
        m = mujoco.MjModel.from_xml_string(mujoco_model_text(setup))
        m.eq_solref[:] = SOLREF
        m.eq_solimp[:] = SOLIMP
        m.opt.gravity[:] = [0.0, 0.0, -setup.platform.gravity]
        m.opt.integrator = mujoco.mjtIntegrator.mjINT_RK4
        m.opt.timestep = setup.scenario.dt / substeps
        self.mujoco, self.m, self.d = mujoco, m, mujoco.MjData(m)
        self.slide_q = np.array([m.joint(f"leg{i + 1}_prismatic").qposadr[0] for i in range(6)])
        self.slide_v = np.array([m.joint(f"leg{i + 1}_prismatic").dofadr[0] for i in range(6)])
        self.leg_q = np.array([m.jnt_qposadr[j] for j in range(m.njnt) if m.jnt_type[j] != mujoco.mjtJoint.mjJNT_FREE])
        self.free_q = int(m.joint("platform_joint").qposadr[0])
        self.body = int(m.body("platform").id)
        self.home_lengths = setup.platform.leg_lengths(setup.platform.home_pose)
        act = setup.actuator
        m.dof_armature[self.slide_v] = np.broadcast_to(act.M_A, (6,))
        #: ``C_A`` plus the seals' viscous friction [N s/m], (6,): the force law's velocity term.
        self.damping = np.broadcast_to(np.asarray(act.C_A, dtype=float), (6,)) + np.asarray(act.viscous_friction)
        self.fc = np.broadcast_to(np.asarray(act.coulomb_friction, dtype=float), (6,))
        self.vs = float(act.coulomb_velocity)
        self.valve = np.zeros(6)

    def forces(self, m: Any, d: Any) -> None:
        """Eq. 20's leg forces at this RK4 stage's leg rates (MuJoCo's control callback)."""
        ld = d.qvel[self.slide_v]
        d.qfrc_applied[self.slide_v] = self.valve - self.damping * ld - self.fc * np.tanh(ld / self.vs)

    def assemble(self, q0: np.ndarray) -> None:
        """Platform at pose ``q0`` at rest, the legs' joints solved so that every loop closes (Gauss-Newton)."""
        mj, m, d = self.mujoco, self.m, self.d
        d.qpos[:] = m.qpos0
        d.qvel[:] = 0.0
        d.qpos[self.free_q : self.free_q + 3] = q0[:3]
        quat = np.empty(4)
        mj.mju_mat2Quat(quat, rpy_to_matrix(np.asarray(q0[3:], dtype=float)).ravel())
        d.qpos[self.free_q + 3 : self.free_q + 7] = quat
        legs_v = np.array([m.jnt_dofadr[j] for j in range(m.njnt) if m.jnt_type[j] != mj.mjtJoint.mjJNT_FREE])
        for _ in range(50):
            mj.mj_forward(m, d)
            rows = d.efc_type == mj.mjtConstraint.mjCNSTR_EQUALITY
            r = d.efc_pos[rows]
            if np.max(np.abs(r)) < 1e-13:
                break
            J = d.efc_J.reshape(d.nefc, m.nv)[rows][:, legs_v]
            d.qpos[self.leg_q] -= np.linalg.lstsq(J, r, rcond=None)[0]
        else:
            raise CrossCheckError(f"MuJoCo's model does not close its loops at the start pose {np.round(q0, 4)}")

    def lengths(self) -> tuple[np.ndarray, np.ndarray]:
        """Leg lengths [m] and rates [m/s]."""
        return self.home_lengths + self.d.qpos[self.slide_q], self.d.qvel[self.slide_v].copy()

    def pose(self) -> np.ndarray:
        """The platform's position [m] and roll-pitch-yaw [rad] (``R = Rz Ry Rx``)."""
        return np.concatenate([self.d.xpos[self.body], matrix_to_rpy(self.d.xmat[self.body].reshape(3, 3))])

    def violation(self) -> float:
        """The largest equality-constraint violation [m]."""
        rows = self.d.efc_type == self.mujoco.mjtConstraint.mjCNSTR_EQUALITY
        return float(np.max(np.abs(self.d.efc_pos[rows]))) if np.any(rows) else 0.0


def crosscheck(
    s: Scenario,
    controller: str = "pid",
    *,
    loop: str = "closed",
    substeps: int = DEFAULT_SUBSTEPS,
    setup: Setup | None = None,
) -> CrossCheck:
    """Run ``controller`` on the package's linear plant and on MuJoCo; the two runs and their difference.

    Args:
        s: The scenario (its plant must be ``"linear"``: MuJoCo models the rigid body, and
            Eq. 20's force law is the only part both runs share).
        controller: A registered controller name (built as ``compare`` builds it).
        loop: ``"closed"``: each engine's controller reads its own engine's legs; ``"open"``:
            MuJoCo replays the package's commands.
        substeps: MuJoCo's RK4 steps per control period.
        setup: A prebuilt :func:`~stewart_pin.analysis.runs.build` of ``s``.

    Raises:
        CrossCheckError: MuJoCo is not installed, or the scenario's plant is not the linear one.
        InputError: A bad ``loop`` or ``substeps``.
    """
    if loop not in ("closed", "open"):
        raise InputError("loop", f"must be 'closed' or 'open', got {loop!r}")
    if not (isinstance(substeps, int) and 1 <= substeps <= 10_000):
        raise InputError("substeps", f"must be an integer in [1, 10000], got {substeps!r}")
    if s.plant != "linear":
        raise CrossCheckError(
            f"crosscheck runs the linear plant (Eq. 20 on the rigid body); the scenario's plant is {s.plant!r} "
            "(--set plant=linear)"
        )
    if s.arm is not None or s.disturbance is not None or s.events or s.payload_step is not None:
        raise CrossCheckError("crosscheck takes a scenario without [arm], [disturbance], events or a payload step")
    mujoco = _mujoco()
    setup = setup if setup is not None else build(s)
    reg = registry()
    options = designed_options(setup, [controller], reg)[controller]
    package = run(s, controller, setup=setup, controllers=reg, options=options)
    n = len(package.t)
    engine = _Engine(mujoco, setup, substeps)
    engine.assemble(package.q[0])
    ctrl = make_controller(s, controller, setup, reg, options)
    sensor, rng = Sensor(s.sensor_noise, s.sensor_resolution), np.random.default_rng(s.seed)
    act = setup.actuator
    lengths_out, pose_out, viol = np.empty((n, 6)), np.empty((n, 6)), np.empty(n)
    wall0 = time.perf_counter()
    mujoco.set_mjcb_control(engine.forces)
    try:
        for k in range(n):
            t = float(package.t[k])
            mujoco.mj_forward(engine.m, engine.d)
            lengths, _ = engine.lengths()
            lengths_out[k], pose_out[k], viol[k] = lengths, engine.pose(), engine.violation()
            if loop == "closed":
                measured = sensor.measure(lengths, rng)
                if k == 0 and callable(getattr(ctrl, "reset", None)):
                    ctrl.reset(t, measured.copy())
                ref = LegReference(
                    package.l_ref[k].copy(),
                    package.ld_ref[k].copy(),
                    package.ldd_ref[k].copy(),
                    package.q_ref[k].copy(),
                )
                u = np.asarray(ctrl.step(t, measured, ref), dtype=float)
            else:
                u = package.u[k]
            engine.valve = act.force(u)
            for _ in range(substeps):
                mujoco.mj_step(engine.m, engine.d)
            if not np.all(np.isfinite(engine.d.qpos)):
                raise CrossCheckError(f"MuJoCo's state became non-finite at {t:.3f} s")
    finally:
        mujoco.set_mjcb_control(None)
    wall = time.perf_counter() - wall0
    return CrossCheck(
        s.name,
        controller if loop == "closed" else f"{controller}'s commands",
        loop,
        package.t.copy(),
        package,
        lengths_out,
        pose_out,
        viol,
        float(engine.m.opt.timestep),
        SOLREF,
        SOLIMP,
        str(mujoco.__version__),
        wall,
        {"package_status": package.meta.get("status"), "rig": setup.rig.name},
    )
