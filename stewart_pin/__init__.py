"""stewart-pin: exact closed-chain dynamics and control of hydraulic Stewart platforms.

Attributes are loaded lazily (PEP 562), so ``import stewart_pin.control`` does not
load Pinocchio.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

__version__ = "0.1.0"

_LAZY = {
    "StewartPlatform": "stewart_pin.platform",
    "reference_urdf_path": "stewart_pin.platform",
    "StewartGeometry": "stewart_pin.geometry",
    "StewartKinematics": "stewart_pin.kinematics",
    "generate_urdf": "stewart_pin.urdf_writer",
    "write_urdf": "stewart_pin.urdf_writer",
    "TaskSpaceDynamics": "stewart_pin.dynamics",
    "CylinderSpaceDynamics": "stewart_pin.dynamics",
    "HydraulicActuator": "stewart_pin.actuator",
    "TotalDynamics": "stewart_pin.actuator",
    "NominalModel": "stewart_pin.nominal",
    "PerturbationDecomposition": "stewart_pin.nominal",
    "StewartError": "stewart_pin.errors",
    "InputError": "stewart_pin.errors",
    "WorkspaceError": "stewart_pin.errors",
    "StrokeLimitError": "stewart_pin.errors",
    "JointLimitError": "stewart_pin.errors",
    "SingularityError": "stewart_pin.errors",
    "ForwardKinematicsError": "stewart_pin.errors",
    "URDFError": "stewart_pin.errors",
    "UnsafeURDFError": "stewart_pin.errors",
    "SimulationError": "stewart_pin.errors",
}

__all__ = sorted(_LAZY) + ["__version__"]

if TYPE_CHECKING:  # pragma: no cover
    from .actuator import HydraulicActuator, TotalDynamics
    from .dynamics import CylinderSpaceDynamics, TaskSpaceDynamics
    from .errors import (
        ForwardKinematicsError,
        InputError,
        JointLimitError,
        SimulationError,
        SingularityError,
        StewartError,
        StrokeLimitError,
        UnsafeURDFError,
        URDFError,
        WorkspaceError,
    )
    from .geometry import StewartGeometry
    from .kinematics import StewartKinematics
    from .nominal import NominalModel, PerturbationDecomposition
    from .platform import StewartPlatform, reference_urdf_path
    from .urdf_writer import generate_urdf, write_urdf


def __getattr__(name: str) -> Any:
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module 'stewart_pin' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return __all__
