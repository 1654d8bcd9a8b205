"""Observers, fuzzy adaptive network and sliding mode controllers (numpy only).

Installed and imported as ``stewart_pin.control``; never as a top-level
``control`` package, a name that belongs to python-control.
"""

if __name__ != "stewart_pin.control":  # pragma: no cover - guard against a wrong install
    raise ImportError(
        f"this package must be imported as 'stewart_pin.control', not {__name__!r}; "
        "the top-level name 'control' belongs to python-control"
    )

from .batching import Batchable
from .errors import (
    CallOrderError,
    ControlError,
    ControlInputError,
    ControllerStateError,
    GainError,
    RegistryError,
    UnknownControllerError,
)
from .eso import ExtendedStateObserver
from .estimator import PerturbationEstimator
from .fuzzy import FANConfig, FuzzyAdaptiveNetwork, bell
from .gains import ESOGains, ObserverGains, SlidingGains, SPOGains
from .model import LegLimits, NominalLegModel, StateForm, state_form
from .observer import SlidingPerturbationObserver, SlidingStateObserver, observer_error_matrix
from .pid import LegPID, PIDGains
from .registry import ControllerRegistry, ControllerSpec, default_registry
from .smc import ConventionalSMC, PrintedSMC, SMCWithESO, SMCWithESOFAN, SMCWithFAN, SMCWithSPO

__all__ = [
    "ControlError",
    "ControlInputError",
    "ControllerStateError",
    "GainError",
    "UnknownControllerError",
    "RegistryError",
    "CallOrderError",
    "PerturbationEstimator",
    "FANConfig",
    "FuzzyAdaptiveNetwork",
    "bell",
    "ObserverGains",
    "SlidingGains",
    "SPOGains",
    "ESOGains",
    "ExtendedStateObserver",
    "NominalLegModel",
    "LegLimits",
    "StateForm",
    "state_form",
    "SlidingPerturbationObserver",
    "SlidingStateObserver",
    "observer_error_matrix",
    "LegPID",
    "PIDGains",
    "ControllerRegistry",
    "ControllerSpec",
    "default_registry",
    "ConventionalSMC",
    "SMCWithFAN",
    "PrintedSMC",
    "SMCWithSPO",
    "SMCWithESO",
    "SMCWithESOFAN",
    "Batchable",
]
