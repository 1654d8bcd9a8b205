"""The :class:`StewartPlatform`: a closed-chain URDF loaded in Pinocchio.

It joins the checked URDF description (:mod:`stewart_pin.model.urdf_loader`), the
Pinocchio model of the open tree, the closed-form kinematics
(:mod:`stewart_pin.model.kinematics`) and the exact reduced dynamics
(:mod:`stewart_pin.model.dynamics`).
"""

from __future__ import annotations

import io
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

from ..display import html_table
from ..errors import URDFError
from ..lazy import lazy_module
from ..params import check_number
from .dynamics import ClosedChainDynamics, CylinderSpaceDynamics, TaskSpaceDynamics, TreeState
from .geometry import StewartGeometry
from .kinematics import StewartKinematics
from .mjcf import mjcf_to_urdf
from .state import ClosedChainState
from .urdf_loader import URDFDescription, load_urdf_file, parse_urdf
from .urdf_writer import generate_urdf

yourdfpy = lazy_module("yourdfpy")  # imported at its first use: a URDF file to validate (stewart_pin.lazy)

__all__ = ["StewartPlatform", "reference_urdf_path"]

STANDARD_GRAVITY = 9.81


def reference_urdf_path() -> Path:
    """Path of the packaged reference URDF (found through ``importlib.resources``)."""
    return Path(str(resources.files("stewart_pin.urdf").joinpath("stewart_platform.urdf")))


class StewartPlatform:
    """A 6-UPS hydraulic Stewart platform with exact closed-chain kinematics and dynamics.

    Build it with :meth:`from_urdf` or :meth:`from_geometry`. It owns its parts
    (composition): the checked URDF description, the Pinocchio model of the
    open tree, the closed-form kinematics and the reduced dynamics. Every
    dynamic quantity is computed from an immutable :class:`ClosedChainState`
    (:meth:`state`); no result depends on earlier calls, and one platform may
    serve several threads at once. It pickles by its description (process
    pools, Dask).

    Attributes:
        urdf_path: File the platform was loaded from (``None`` if built from text).
        description: The checked URDF description.
        model: Pinocchio model of the open tree (nq 25, nv 24).
        kinematics: Closed-form kinematics.
        dynamics: Reduced dynamics (Eq. 18-19) on ``model``.
        gravity: Gravitational acceleration along -z [m/s^2].

    """

    def __init__(
        self,
        description: URDFDescription,
        urdf_path: Path | None = None,
        gravity: float = STANDARD_GRAVITY,
    ) -> None:
        """Build from a checked description (use :meth:`from_urdf` instead)."""
        gravity = check_number("StewartPlatform", "gravity", gravity, 0.0, unit="m/s^2")
        self.urdf_path = urdf_path
        self.description = description
        self.gravity = float(gravity)
        try:
            model = pin.buildModelFromXML(description.text)
        except Exception as exc:  # Pinocchio raises bare RuntimeError/ValueError
            raise URDFError(description.file, "", f"Pinocchio cannot build the model: {exc}") from exc
        model.gravity = pin.Motion(np.array([0.0, 0.0, -self.gravity, 0.0, 0.0, 0.0]))
        self.model = model
        self.kinematics = _kinematics_from(description)
        self.dynamics = ClosedChainDynamics(model, self.kinematics, description)

    # ------------------------------------------------------------ construction
    @classmethod
    def from_urdf(cls, path: str | Path | None = None, *, gravity: float = STANDARD_GRAVITY) -> StewartPlatform:
        """Load a closed-chain 6-UPS URDF.

        Args:
            path: URDF file; ``None`` loads the packaged reference platform.
            gravity: Gravitational acceleration along -z [m/s^2]; 0 switches it off.

        Raises:
            URDFError: The file is unreadable, malformed, or not a 6-UPS platform.
            UnsafeURDFError: It declares a DOCTYPE or entities.

        """
        p = reference_urdf_path() if path is None else Path(path)
        desc = load_urdf_file(p)
        _validate_with_yourdfpy(desc)
        return cls(desc, urdf_path=p.resolve(), gravity=gravity)

    @classmethod
    def from_mjcf(
        cls, path: str | Path, *, gravity: float = STANDARD_GRAVITY, spherical_limit: float | None = None
    ) -> StewartPlatform:
        """Load a 6-UPS platform from MJCF through Pinocchio's own parser (``<connect>`` loop closures).

        The model and its six closures are read by Pinocchio, written in the package's
        closed-chain URDF dialect and checked like any URDF (:mod:`stewart_pin.model.mjcf`
        says what of MJCF is supported).

        Raises:
            URDFError: Pinocchio cannot read it, or it is not a supported 6-UPS platform.
        """
        p = Path(path)
        text = mjcf_to_urdf(p, spherical_limit)
        desc = parse_urdf(text, str(p))
        _validate_with_yourdfpy(desc)
        return cls(desc, urdf_path=None, gravity=gravity)

    @classmethod
    def from_geometry(
        cls, geometry: StewartGeometry | None = None, *, gravity: float = STANDARD_GRAVITY
    ) -> StewartPlatform:
        """Build a platform from a geometry through the URDF generator (no file written)."""
        text = generate_urdf(geometry)
        return cls(parse_urdf(text, "<generated>"), urdf_path=None, gravity=gravity)

    def __reduce__(self) -> tuple[Any, ...]:
        """Pickle by description, so platforms travel to worker processes."""
        return (type(self), (self.description, self.urdf_path, self.gravity))

    # --------------------------------------------------------------- summary
    @property
    def home_pose(self) -> np.ndarray:
        """Home pose ``[0, 0, h0, 0, 0, 0]`` [m, rad], shape (6,)."""
        return np.array(self.dynamics.home)

    @property
    def stroke_limits(self) -> np.ndarray:
        """Leg length limits ``[[min, max], ...]`` [m], shape (6, 2)."""
        return np.array(self.kinematics.stroke)

    def body_masses(self) -> dict[str, float]:
        """Mass of every moving body, by link name [kg] (fixed children such as the payload merged into their parent)."""
        child = {self.description.platform_joint: self.description.platform_link}
        for leg in self.description.legs:
            for j in (leg.ujoint_x, leg.ujoint_y, leg.prismatic):
                child[j.name] = j.child
        return {
            child.get(self.model.names[jid], self.model.names[jid]): float(self.model.inertias[jid].mass)
            for jid in range(1, self.model.njoints)
        }

    def __repr__(self) -> str:
        """One line: the model's file, moving mass and stroke (not the memory address)."""
        lo, hi = self.stroke_limits[0]
        name = self.urdf_path.name if self.urdf_path is not None else self.description.file
        return f"StewartPlatform({name}: moving mass {self.total_moving_mass:.1f} kg, stroke [{lo:.3f}, {hi:.3f}] m)"

    def _repr_html_(self) -> str:
        """A notebook's view: the one line, and per leg its length at home and its stroke [m]."""
        home = self.leg_lengths(self.home_pose)
        rows = [[i + 1, f"{home[i]:.4f}", f"{lo:.4f}", f"{hi:.4f}"] for i, (lo, hi) in enumerate(self.stroke_limits)]
        z = self.home_pose[2]
        notes = [f"home pose at z = {z:.4f} m; gravity {self.gravity:g} m/s^2"]
        return html_table(repr(self), ["leg", "length at home [m]", "stroke min [m]", "stroke max [m]"], rows, notes)

    @property
    def total_moving_mass(self) -> float:
        """Mass of everything that moves: platform, payload and six legs [kg]."""
        return float(sum(self.model.inertias[j].mass for j in range(1, self.model.njoints)))

    # ----------------------------------------------------------- kinematics
    def leg_lengths(self, q: np.ndarray) -> np.ndarray:
        """Leg lengths [m] of pose(s) ``q`` (shape (6,) or (N, 6)); see :class:`StewartKinematics`."""
        return self.kinematics.leg_lengths(q)

    def leg_jacobian(self, q: np.ndarray) -> np.ndarray:
        """Leg Jacobian ``J = dl/dq``, shape (6, 6) or (N, 6, 6)."""
        return self.kinematics.leg_jacobian(q)

    def leg_jacobian_dot(self, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        """``dJ/dt`` along ``qd``, shape (6, 6) or (N, 6, 6)."""
        return self.kinematics.leg_jacobian_dot(q, qd)

    def forward_kinematics(self, lengths: np.ndarray, guess: np.ndarray | None = None) -> np.ndarray:
        """Pose [m, rad] from six leg lengths; see :meth:`StewartKinematics.forward_kinematics`."""
        return self.kinematics.forward_kinematics(lengths, guess)

    def check_pose(self, q: np.ndarray) -> None:
        """Raise the package's workspace error if pose ``q`` violates a limit."""
        self.kinematics.check_pose(q)

    # -------------------------------------------------------------- dynamics
    def state(self, q: np.ndarray, qd: np.ndarray) -> ClosedChainState:
        """The immutable :class:`ClosedChainState` of pose ``q`` and rate ``qd`` (each (6,) [m, rad], [m/s, rad/s])."""
        return self.dynamics.state(q, qd)

    def tree_state(self, q: np.ndarray, qd: np.ndarray | None = None) -> TreeState:
        """Closed-loop tree ``Q``, ``S``, ``Sdot``, ``Qd`` of pose(s) ``q``; see :meth:`ClosedChainDynamics.tree_state`."""
        return self.dynamics.tree_state(q, qd)

    def configuration(self, q: np.ndarray) -> np.ndarray:
        """Full Pinocchio configuration (nq,) of pose ``q``, every loop closed."""
        return self.dynamics.configuration(q)

    def task_space_dynamics(self, q: np.ndarray, qd: np.ndarray) -> TaskSpaceDynamics:
        """Eq. 18 ``M``, ``C``, ``G``, ``J``, ``Jdot`` at one state (6,) or a batch (N, 6)."""
        return self.dynamics.task_space_dynamics(q, qd)

    def cylinder_space_dynamics(self, q: np.ndarray, qd: np.ndarray) -> CylinderSpaceDynamics:
        """Eq. 19 ``M~``, ``C~``, ``G~`` at one state; raises ``SingularityError`` near a singularity."""
        return self.dynamics.cylinder_space_dynamics(q, qd)

    def cylinder_space_dynamics_batch(self, q: np.ndarray, qd: np.ndarray) -> CylinderSpaceDynamics:
        """Eq. 19 for N states (shapes (N, 6)); arrays carry a leading N axis."""
        return self.dynamics.cylinder_space_dynamics_batch(q, qd)

    def forward_dynamics(self, q: np.ndarray, qd: np.ndarray, f: np.ndarray) -> np.ndarray:
        """Pose acceleration [m/s^2, rad/s^2] under leg forces ``f`` [N] (Eq. 18 solved for ``qdd``)."""
        return self.dynamics.forward_dynamics(q, qd, f)

    def inverse_dynamics(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> np.ndarray:
        """Leg forces [N] that produce ``qdd`` at ``(q, qd)``."""
        return self.dynamics.inverse_dynamics(q, qd, qdd)

    def leg_rates(self, q: np.ndarray, qd: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Leg lengths [m], rates ``J qd`` [m/s] and ``Jdot qd`` [m/s^2] at one state (fresh arrays)."""
        return self.dynamics.leg_rates(q, qd)

    def kinetic_energy(self, q: np.ndarray, qd: np.ndarray) -> float:
        """Kinetic energy of every body [J]."""
        return self.dynamics.kinetic_energy(q, qd)

    def potential_energy(self, q: np.ndarray) -> float:
        """Gravitational potential energy of every body [J] (zero at z = 0 of the base)."""
        return self.dynamics.potential_energy(q)

    def loop_closure_error(self, Q: np.ndarray) -> np.ndarray:
        """Distance between each rod tip and its platform anchor [m], shape (6,), by Pinocchio's forward kinematics of ``Q``."""
        return self.dynamics.loop_closure_error(Q)


def _kinematics_from(desc: URDFDescription) -> StewartKinematics:
    legs = desc.legs
    stroke = np.array([[leg.prismatic.lower, leg.prismatic.upper] for leg in legs], dtype=float)
    ujl = np.array(
        [[[leg.ujoint_x.lower, leg.ujoint_x.upper], [leg.ujoint_y.lower, leg.ujoint_y.upper]] for leg in legs],
        dtype=float,
    )
    sph = np.array([leg.closure.limit for leg in legs], dtype=float)
    return StewartKinematics(
        base_joints=desc.base_joint_centres(),
        platform_joints=desc.platform_joint_centres(),
        ujoint_frames=desc.ujoint_frames(),
        stroke=stroke,
        ujoint_limits=ujl,
        spherical_limits=sph,
    )


def _validate_with_yourdfpy(desc: URDFDescription) -> None:
    """Let yourdfpy load and validate the tree (links, joints, materials)."""
    try:
        urdf = yourdfpy.URDF.load(
            io.BytesIO(desc.text.encode("utf-8")),
            build_scene_graph=False,
            load_meshes=False,
            build_collision_scene_graph=False,
        )
        ok = urdf.validate()
    except Exception as exc:
        raise URDFError(desc.file, "", f"yourdfpy cannot load the tree: {exc}") from exc
    if not ok:
        raise URDFError(desc.file, "", "yourdfpy's validation of the tree failed")
