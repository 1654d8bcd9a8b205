"""stewart-pin: exact closed-chain dynamics and control of hydraulic Stewart platforms.

Attributes are loaded lazily (PEP 562), so ``import stewart_pin.control`` does not
load Pinocchio.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

__version__ = "0.1.0"

_LAZY = {
    "StewartPlatform": "stewart_pin.model.platform",
    "ClosedChainState": "stewart_pin.model.state",
    "reference_urdf_path": "stewart_pin.model.platform",
    "StewartGeometry": "stewart_pin.model.geometry",
    "StewartKinematics": "stewart_pin.model.kinematics",
    "generate_urdf": "stewart_pin.model.urdf_writer",
    "write_urdf": "stewart_pin.model.urdf_writer",
    "TaskSpaceDynamics": "stewart_pin.model.dynamics",
    "CylinderSpaceDynamics": "stewart_pin.model.dynamics",
    "HydraulicActuator": "stewart_pin.model.actuator",
    "TotalDynamics": "stewart_pin.model.actuator",
    "NominalModel": "stewart_pin.model.nominal",
    "PerturbationDecomposition": "stewart_pin.model.nominal",
    "StewartError": "stewart_pin.errors",
    "InputError": "stewart_pin.errors",
    "MissingExtraError": "stewart_pin.errors",
    "ParameterError": "stewart_pin.errors",
    "WorkspaceError": "stewart_pin.errors",
    "StrokeLimitError": "stewart_pin.errors",
    "JointLimitError": "stewart_pin.errors",
    "SingularityError": "stewart_pin.errors",
    "ForwardKinematicsError": "stewart_pin.errors",
    "URDFError": "stewart_pin.errors",
    "UnsafeURDFError": "stewart_pin.errors",
    "SimulationError": "stewart_pin.errors",
    "simulate": "stewart_pin.simulation.simulator",
    "Sensor": "stewart_pin.simulation.simulator",
    "SimulationResult": "stewart_pin.simulation.results",
    "LinearPlant": "stewart_pin.simulation.plants",
    "HydraulicPlant": "stewart_pin.simulation.plants",
    "HydraulicParameters": "stewart_pin.model.hydraulics",
    "Plant": "stewart_pin.simulation.plants",
    "SwitchedPlant": "stewart_pin.simulation.plants",
    "default_plants": "stewart_pin.simulation.plants",
    "DecoupledLegPlant": "stewart_pin.simulation.plants",
    "SumOfSines": "stewart_pin.simulation.trajectory",
    "Sine": "stewart_pin.simulation.trajectory",
    "identify_nominal": "stewart_pin.simulation.identification",
    "linearise": "stewart_pin.simulation.linearisation",
    "LinearisedPlant": "stewart_pin.simulation.linearisation",
    "Rig": "stewart_pin.rig",
    "RigSummary": "stewart_pin.rig",
}

_SUBMODULES = {"atomic", "errors", "model", "params", "rig", "simulation"}

__all__ = sorted(_LAZY) + ["__version__"]

if TYPE_CHECKING:  # pragma: no cover
    from .errors import (
        ForwardKinematicsError,
        InputError,
        JointLimitError,
        MissingExtraError,
        ParameterError,
        SimulationError,
        SingularityError,
        StewartError,
        StrokeLimitError,
        UnsafeURDFError,
        URDFError,
        WorkspaceError,
    )
    from .model.actuator import HydraulicActuator, TotalDynamics
    from .model.dynamics import CylinderSpaceDynamics, TaskSpaceDynamics
    from .model.geometry import StewartGeometry
    from .model.hydraulics import HydraulicParameters
    from .model.kinematics import StewartKinematics
    from .model.nominal import NominalModel, PerturbationDecomposition
    from .model.platform import StewartPlatform, reference_urdf_path
    from .model.state import ClosedChainState
    from .model.urdf_writer import generate_urdf, write_urdf
    from .rig import Rig, RigSummary
    from .simulation.identification import identify_nominal
    from .simulation.linearisation import LinearisedPlant, linearise
    from .simulation.plants import DecoupledLegPlant, HydraulicPlant, LinearPlant, Plant, SwitchedPlant, default_plants
    from .simulation.results import SimulationResult
    from .simulation.simulator import Sensor, simulate
    from .simulation.trajectory import Sine, SumOfSines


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
