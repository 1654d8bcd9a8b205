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
    "simulate": "stewart_pin.simulation",
    "Sensor": "stewart_pin.simulation",
    "SimulationResult": "stewart_pin.results",
    "LinearPlant": "stewart_pin.plants",
    "HydraulicPlant": "stewart_pin.plants",
    "HydraulicParameters": "stewart_pin.plants",
    "DecoupledLegPlant": "stewart_pin.plants",
    "SumOfSines": "stewart_pin.trajectory",
    "Sine": "stewart_pin.trajectory",
    "identify_nominal": "stewart_pin.identification",
}

_SUBMODULES = {
    "actuator",
    "atomic",
    "dynamics",
    "errors",
    "geometry",
    "identification",
    "kinematics",
    "nominal",
    "plants",
    "platform",
    "results",
    "rotations",
    "simulation",
    "trajectory",
    "urdf_loader",
    "urdf_writer",
    "validation",
    "velocity_map",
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
    from .identification import identify_nominal
    from .kinematics import StewartKinematics
    from .nominal import NominalModel, PerturbationDecomposition
    from .plants import DecoupledLegPlant, HydraulicParameters, HydraulicPlant, LinearPlant
    from .platform import StewartPlatform, reference_urdf_path
    from .results import SimulationResult
    from .simulation import Sensor, simulate
    from .trajectory import Sine, SumOfSines
    from .urdf_writer import generate_urdf, write_urdf


def __getattr__(name: str) -> Any:
    if name in _SUBMODULES:
        return importlib.import_module(f"stewart_pin.{name}")
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module 'stewart_pin' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return __all__
