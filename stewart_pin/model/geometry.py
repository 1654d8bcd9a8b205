"""Geometry and inertial parameters of a 6-UPS Stewart platform.

One frozen dataclass, :class:`StewartGeometry`, holds everything the URDF
generator needs. Joint layout follows the usual motion-simulator arrangement:
the six base joints (universal joints) sit in three pairs on a circle, the six
platform joints (spherical joints) in three pairs turned by 60 deg, and leg ``i``
joins base joint ``i`` to the platform joint nearest to it in the neighbouring
pair. Conventions (frames, pose coordinates) are those of the README.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, fields

import numpy as np

from ..errors import ParameterError
from ..params import check_number

__all__ = ["StewartGeometry"]


@dataclass(frozen=True)
class StewartGeometry:
    """Geometry, stroke and inertias of the reference hydraulic motion simulator.

    The defaults describe a mid-size 6-UPS hydraulic simulator: 1.0 m base joint
    radius, 0.6 m platform joint radius, home height 1.2 m (home leg length
    1.371 m), a 150 kg platform frame carrying a 250 kg payload (the paper's
    load), and legs made of a universal-joint cross, a cylinder barrel and a
    piston rod with the masses of a 0.5 m-stroke, 100 mm-bore cylinder.

    Attributes:
        base_radius: Radius of the circle of universal-joint centres [m].
        platform_radius: Radius of the circle of spherical-joint centres [m].
        base_pair_angle: Angle between the two joints of a base pair [rad].
        platform_pair_angle: Angle between the two joints of a platform pair [rad].
        home_height: Height of the platform joint plane above the base joint
            plane at the home pose [m].
        stroke_min: Shortest leg length (joint centre to joint centre) [m].
        stroke_max: Longest leg length [m].
        ujoint_limit: Largest angle of each universal-joint axis, measured from
            the home leg direction [rad].
        spherical_limit: Largest angle between a leg and the platform normal at
            its spherical joint [rad].
        platform_mass: Mass of the platform frame [kg].
        platform_plate_radius: Radius of the platform plate (inertia, visual) [m].
        platform_thickness: Thickness of the platform plate [m].
        payload_mass: Mass of the payload rigidly fixed on the platform [kg];
            0 removes the payload link.
        payload_size: Edge lengths (x, y, z) of the payload box [m].
        payload_height: Height of the payload centre of mass above the platform
            frame origin [m].
        payload_offset_x: Horizontal offset of the payload's centre of mass from the
            platform's centre along the platform's x axis [m] (a load placed off centre).
        payload_offset_y: The same along the platform's y axis [m].
        cross_mass: Mass of a universal-joint cross [kg].
        cylinder_mass: Mass of a cylinder barrel [kg].
        cylinder_length: Length of a barrel from the universal-joint centre [m].
        cylinder_radius: Outer radius of a barrel [m].
        rod_mass: Mass of a piston rod with its piston [kg].
        rod_length: Length of a rod, measured back from the spherical joint [m].
        rod_radius: Radius of a rod [m].
        base_plate_radius: Radius of the (fixed) base plate, visual only [m].

    """

    def __repr__(self) -> str:
        """The sizes that set the mechanism, at 4 significant digits (the fields are listed in the docstring)."""
        return (
            f"StewartGeometry(radii {self.base_radius:.4g}/{self.platform_radius:.4g} m, home height "
            f"{self.home_height:.4g} m, stroke [{self.stroke_min:.4g}, {self.stroke_max:.4g}] m, platform "
            f"{self.platform_mass:.4g} kg, payload {self.payload_mass:.4g} kg)"
        )

    base_radius: float = 1.0
    platform_radius: float = 0.6
    base_pair_angle: float = math.radians(20.0)
    platform_pair_angle: float = math.radians(20.0)
    home_height: float = 1.2
    stroke_min: float = 1.12
    stroke_max: float = 1.62
    ujoint_limit: float = math.radians(40.0)
    spherical_limit: float = math.radians(60.0)
    platform_mass: float = 150.0
    platform_plate_radius: float = 0.7
    platform_thickness: float = 0.08
    payload_mass: float = 250.0
    payload_size: tuple[float, float, float] = (0.8, 0.8, 0.4)
    payload_height: float = 0.24
    payload_offset_x: float = 0.0
    payload_offset_y: float = 0.0
    cross_mass: float = 0.5
    cylinder_mass: float = 15.0
    cylinder_length: float = 1.0
    cylinder_radius: float = 0.06
    rod_mass: float = 8.0
    rod_length: float = 0.9
    rod_radius: float = 0.025
    base_plate_radius: float = 1.15

    def __post_init__(self) -> None:
        """Validate every field; raise :class:`~stewart_pin.errors.ParameterError` naming field, value and range."""
        for f in fields(self):
            if f.name not in ("payload_mass", "payload_size", "payload_height", "payload_offset_x", "payload_offset_y"):
                # a mass up to 10,000 t, a length up to 1 km: beyond, a typo, and sums that could overflow
                high = 1e7 if f.name.endswith("_mass") else 1e3 if not f.name.endswith(("_angle", "_limit")) else None
                check_number(self, f.name, getattr(self, f.name), 0.0, high, low_open=True)
        check_number(self, "payload_mass", self.payload_mass, 0.0, 1e7, unit="kg")
        check_number(self, "payload_height", self.payload_height, unit="m")
        for name in ("payload_offset_x", "payload_offset_y"):  # within the plate it sits on
            check_number(
                self, name, getattr(self, name), -self.platform_plate_radius, self.platform_plate_radius, unit="m"
            )
        size = self.payload_size
        if not (isinstance(size, (tuple, list)) and len(size) == 3):
            raise ParameterError(self, "payload_size", size, "must be three numbers > 0 [m]")
        for s in size:
            check_number(self, "payload_size", s, 0.0, low_open=True, unit="m")
        for name in ("base_pair_angle", "platform_pair_angle"):
            check_number(
                self, name, getattr(self, name), 0.0, math.radians(120.0), low_open=True, high_open=True, unit="rad"
            )
        for name in ("ujoint_limit", "spherical_limit"):
            check_number(self, name, getattr(self, name), 0.0, math.pi / 2, low_open=True, high_open=True, unit="rad")
        if not self.stroke_min < self.stroke_max:
            raise ParameterError(self, "stroke_min", self.stroke_min, f"must be < stroke_max = {self.stroke_max!r} [m]")
        home = float(self.home_leg_length)
        if not self.stroke_min < home < self.stroke_max:
            raise ParameterError(
                self,
                "home_height",
                self.home_height,
                f"gives a home leg length of {home:.4f} m, outside the stroke [{self.stroke_min}, {self.stroke_max}] m;"
                " change home_height or the stroke",
            )
        if self.rod_length >= self.stroke_min:
            raise ParameterError(
                self,
                "rod_length",
                self.rod_length,
                f"must be shorter than stroke_min = {self.stroke_min!r} m (the rod would pass through the universal joint)",
            )

    def visual_problems(self) -> list[tuple[str, float, float, str]]:
        """Drawn sizes that do not fit the joints: ``(field, value, least value, why)`` per problem [m].

        A rod too short to reach its cylinder at full extension is drawn floating, a plate smaller
        than its joint circle with the joints hanging off it; neither changes the dynamics (the
        bodies' masses and inertias are their own fields), so each is a warning.
        """
        out = []
        if self.cylinder_length + self.rod_length < self.stroke_max:
            out.append(
                (
                    "rod_length",
                    self.rod_length,
                    self.stroke_max - self.cylinder_length,
                    f"to reach its cylinder at full extension (cylinder_length + rod_length >= stroke_max = {self.stroke_max:g} m)",
                )
            )
        for plate, circle in (("base_plate_radius", "base_radius"), ("platform_plate_radius", "platform_radius")):
            if getattr(self, plate) < getattr(self, circle):
                out.append((plate, getattr(self, plate), getattr(self, circle), f"to reach its joints ({circle})"))
        return out

    # ----------------------------------------------------------------- joints
    def base_joint_angles(self) -> np.ndarray:
        """Polar angles of the six base joints [rad], shape (6,), counter-clockwise.

        Pairs are centred at 0, 120 and 240 deg: ``[-h, h, 120-h, 120+h, 240-h, 240+h]``
        with ``h = base_pair_angle / 2``.
        """
        h = self.base_pair_angle / 2
        centres = np.radians([0.0, 0.0, 120.0, 120.0, 240.0, 240.0])
        return centres + np.array([-h, h, -h, h, -h, h])

    def platform_joint_angles(self) -> np.ndarray:
        """Polar angles of the six platform joints [rad], shape (6,).

        Platform pairs are centred at 60, 180 and 300 deg. Leg ``i`` joins base
        joint ``i`` to the nearest joint of the neighbouring platform pair:
        ``[300+h, 60-h, 60+h, 180-h, 180+h, 300-h]`` with ``h = platform_pair_angle / 2``.
        """
        h = self.platform_pair_angle / 2
        centres = np.radians([300.0, 60.0, 60.0, 180.0, 180.0, 300.0])
        return centres + np.array([h, -h, h, -h, h, -h])

    def base_joints(self) -> np.ndarray:
        """Universal-joint centres ``b_i`` in the base frame [m], shape (6, 3)."""
        ang = self.base_joint_angles()
        return np.column_stack([self.base_radius * np.cos(ang), self.base_radius * np.sin(ang), np.zeros(6)])

    def platform_joints(self) -> np.ndarray:
        """Spherical-joint centres ``a_i`` in the platform frame [m], shape (6, 3)."""
        ang = self.platform_joint_angles()
        return np.column_stack([self.platform_radius * np.cos(ang), self.platform_radius * np.sin(ang), np.zeros(6)])

    @property
    def home_pose(self) -> np.ndarray:
        """Home pose ``q0 = [0, 0, h0, 0, 0, 0]`` [m, rad], shape (6,)."""
        return np.array([0.0, 0.0, self.home_height, 0.0, 0.0, 0.0])

    @property
    def home_leg_length(self) -> float:
        """Leg length at the home pose [m] (the same for all six legs)."""
        d = self.platform_joints() + np.array([0, 0, self.home_height]) - self.base_joints()
        return float(np.linalg.norm(d[0]))

    def ujoint_frames(self) -> np.ndarray:
        """Orientation of each universal-joint frame in the base frame, shape (6, 3, 3).

        The frame's z axis is the home leg direction and its x axis (the first
        revolute axis) is horizontal, so both universal-joint angles are zero at
        the home pose and their limits are symmetric.
        """
        d = self.platform_joints() + np.array([0, 0, self.home_height]) - self.base_joints()
        z = d / np.linalg.norm(d, axis=1, keepdims=True)
        x = np.cross(np.array([0.0, 0.0, 1.0]), z)
        x /= np.linalg.norm(x, axis=1, keepdims=True)
        y = np.cross(z, x)
        return np.stack([x, y, z], axis=2)

    # --------------------------------------------------------------- inertias
    @property
    def moving_mass(self) -> float:
        """Mass carried by the legs' spherical joints: platform + payload [kg]."""
        return self.platform_mass + self.payload_mass

    @property
    def leg_mass(self) -> float:
        """Mass of one leg: cross + cylinder + rod [kg]."""
        return self.cross_mass + self.cylinder_mass + self.rod_mass

    def replace(self, **changes: object) -> StewartGeometry:
        """Return a copy with some fields changed (validated again)."""
        return dataclasses.replace(self, **changes)  # type: ignore[arg-type]
