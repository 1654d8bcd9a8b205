"""A scenario's ``[arm]``: which robot arm rides on the platform, where, and how its joints move.

::

    [arm]
    robot = "ur5"                 # example-robot-data's ur3, ur5 or ur10, or a URDF path
    mount = [0.0, 0.0, 0.08]      # its base in the platform's frame [m]
    yaw = 0.0                     # [rad]
    home = [0.0, -1.57, 1.57, -1.57, -1.57, 0.0]   # [rad]
    amplitude = [0.8, 0.6, 0.8, 0.5, 0.5, 0.5]     # [rad]
    frequency = [0.7, 0.9, 1.1, 0.8, 1.2, 1.0]     # [Hz]
    ramp_time = 1.0               # [s]

The arm's joints follow ``home + r(t) amplitude sin(2 pi frequency t + phase)``
(:class:`~stewart_pin.simulation.trajectory.JointMotion`); its inertia and reaction enter the
platform's closed-chain dynamics exactly (:class:`~stewart_pin.simulation.plants.ArmPlant`).
The controllers are not told of it.
"""

from __future__ import annotations

from dataclasses import dataclass
from importlib.metadata import PackageNotFoundError, distribution
from pathlib import Path

import numpy as np

from stewart_pin.errors import StewartError
from stewart_pin.model.arm import MountedArm
from stewart_pin.simulation.trajectory import JointMotion

__all__ = ["ArmSpec", "ArmError", "ROBOTS", "arm_urdf", "build_arm"]

#: The arms example-robot-data ships, by name -> their URDF inside its robots folder.
ROBOTS = {
    "ur3": "ur_description/urdf/ur3_robot.urdf",
    "ur5": "ur_description/urdf/ur5_robot.urdf",
    "ur10": "ur_description/urdf/ur10_robot.urdf",
}


class ArmError(StewartError, ValueError):
    """An ``[arm]`` table the package cannot build: an unknown robot, lists of the wrong length."""


@dataclass(frozen=True)
class ArmSpec:
    """A scenario's ``[arm]`` table (see the module doc for the fields and their units)."""

    robot: str = "ur5"
    mount: tuple[float, float, float] = (0.0, 0.0, 0.08)
    yaw: float = 0.0
    home: tuple[float, ...] = (0.0, -1.57, 1.57, -1.57, -1.57, 0.0)
    amplitude: tuple[float, ...] = (0.8, 0.6, 0.8, 0.5, 0.5, 0.5)
    frequency: tuple[float, ...] = (0.7, 0.9, 1.1, 0.8, 1.2, 1.0)
    phase: tuple[float, ...] = ()
    ramp_time: float = 1.0

    def __post_init__(self) -> None:
        """The motion's lists agree (checked by building it) and the mount has three numbers."""
        if len(self.mount) != 3:
            raise ArmError(f"arm.mount: three numbers [m], got {self.mount!r}")
        try:
            self.motion()
        except StewartError as exc:
            raise ArmError(str(exc)) from exc

    def motion(self) -> JointMotion:
        """The joint trajectory."""
        return JointMotion(
            tuple(self.home), tuple(self.amplitude), tuple(self.frequency), tuple(self.phase), self.ramp_time
        )


def arm_urdf(robot: str, base_dir: Path | None = None) -> Path:
    """The URDF of ``robot``: one of :data:`ROBOTS` (from example-robot-data) or a path (relative to ``base_dir``).

    Raises:
        ArmError: Neither a known robot nor an existing file.
    """
    if robot in ROBOTS:
        try:
            dist = distribution("example-robot-data")
        except PackageNotFoundError:
            raise ArmError(f"arm.robot: {robot!r} comes from example-robot-data, which is not installed") from None
        path = Path(str(dist.locate_file(f"cmeel.prefix/share/example-robot-data/robots/{ROBOTS[robot]}")))
    else:
        path = Path(robot) if base_dir is None or Path(robot).is_absolute() else base_dir / robot
    if not path.is_file():
        raise ArmError(f"arm.robot: {robot!r} is not one of {', '.join(ROBOTS)} nor a URDF file")
    return path


def build_arm(spec: ArmSpec, gravity: float, base_dir: Path | None = None) -> tuple[MountedArm, JointMotion]:
    """The arm on its mount and its joint trajectory.

    Raises:
        ArmError: An unknown robot, or a motion whose length is not the arm's joint count.
    """
    arm = MountedArm(arm_urdf(spec.robot, base_dir), np.asarray(spec.mount, dtype=float), spec.yaw, gravity)
    motion = spec.motion()
    if len(motion.home) != arm.nq:
        raise ArmError(f"arm.home: {spec.robot} has {arm.nq} joints, the motion gives {len(motion.home)}")
    return arm, motion
