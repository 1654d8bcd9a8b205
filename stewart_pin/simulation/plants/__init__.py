"""Plants the simulator integrates: one abstract base, one file per plant, their compiled kernels.

- :mod:`.base`: :class:`Plant` (what the simulator calls) and the parts plants share;
- :mod:`.linear`: the paper's linear cylinder model (Eq. 20-21), ``linear``;
- :mod:`.hydraulic`: servo valves and cylinders with chamber pressures, ``hydraulic``;
- :mod:`.decoupled`: six independent nominal legs, a known system for checks;
- :mod:`.switched`: plants switched at given times (payload steps, events);
- :mod:`.arm`: the linear plant with a robot arm on the platform, its joints prescribed;
- :mod:`.kernels`: the compiled force laws;
- :mod:`.registry`: plants by name (:data:`default_plants`).
"""

from ...model.hydraulics import HydraulicParameters
from .arm import ArmPlant
from .base import RK4_STEP_RADIANS, Disturbance, EndStops, Held, Plant, PoseStatePlant, RigErrors, steps_for_mode
from .decoupled import DecoupledLegPlant
from .hydraulic import HydraulicPlant
from .linear import LinearPlant
from .registry import PlantRegistry, default_plants
from .switched import SwitchedPlant

__all__ = [
    "Plant",
    "PoseStatePlant",
    "Held",
    "EndStops",
    "Disturbance",
    "RigErrors",
    "RK4_STEP_RADIANS",
    "steps_for_mode",
    "LinearPlant",
    "HydraulicPlant",
    "HydraulicParameters",
    "DecoupledLegPlant",
    "SwitchedPlant",
    "ArmPlant",
    "PlantRegistry",
    "default_plants",
]
