"""Servo valve, cylinder and supply of a hydraulic leg: the parameters of the hydraulic plant.

The plant that integrates them is :class:`~stewart_pin.simulation.plants.hydraulic.HydraulicPlant`;
the parameters live in the model layer because a rig (:class:`~stewart_pin.rig.Rig`) is made of
them, and sizing a rig needs no simulator.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..errors import ParameterError
from ..params import check_number

__all__ = ["HydraulicParameters"]


@dataclass(frozen=True)
class HydraulicParameters:
    """Servo valve and cylinder of the reference platform (one set for all legs).

    Values are those of a 100 mm-bore / 56 mm-rod differential cylinder with a
    0.5 m stroke (ISO 6020/2 sizes) fed at 210 bar by a 100 Hz servo valve rated
    60 L/min at 70 bar total drop (35 bar per edge), the catalogue class of
    flight-simulator actuators. Effective bulk modulus 1.0 GPa (mineral oil
    1.4-1.7 GPa, lowered by hoses and entrained air, as usual in design studies).

    Attributes:
        supply_pressure: ``p_s`` [Pa], 50-350 bar.
        return_pressure: ``p_r`` [Pa], 0-10 bar, < supply.
        bulk_modulus: Effective bulk modulus ``beta`` [Pa], 0.2-2 GPa.
        bore_diameter: Piston diameter [m].
        rod_diameter: Rod diameter [m], < bore.
        dead_volume: Volume of each chamber at its end of stroke, lines included [m^3].
        rated_flow: Valve flow at full spool and ``rated_drop`` [m^3/s].
        rated_drop: Pressure drop across the valve (two edges) at ``rated_flow`` [Pa].
        valve_frequency: Spool natural frequency [Hz], 20-300 (the paper's valve: 100 Hz).
        valve_damping: Spool damping ratio, 0.3-1.5.
        leakage: Internal (cross-piston) leakage coefficient [m^3/(s Pa)].
        smoothing_pressure: Pressure below which the square-root law is rounded [Pa],
            so the flow is smooth at zero drop (integrators need it).

    The command that opens the spool fully is the actuator's ``u_max`` (one definition,
    :class:`~stewart_pin.model.actuator.HydraulicActuator`).
    """

    supply_pressure: float = 210e5
    return_pressure: float = 2e5
    bulk_modulus: float = 1.0e9
    bore_diameter: float = 0.100
    rod_diameter: float = 0.056
    dead_volume: float = 8.0e-4
    rated_flow: float = 60.0 / 60000.0
    rated_drop: float = 70e5
    valve_frequency: float = 100.0
    valve_damping: float = 0.7
    leakage: float = 2.0e-13
    smoothing_pressure: float = 1e5

    def __post_init__(self) -> None:
        """Validate every field (:class:`~stewart_pin.errors.ParameterError` with field, value and range)."""
        ranges = {
            "supply_pressure": (50e5, 350e5),
            "return_pressure": (0.0, 10e5),
            "bulk_modulus": (0.2e9, 2.0e9),
            "bore_diameter": (0.01, 0.5),
            "rod_diameter": (0.005, 0.45),
            "dead_volume": (1e-6, 1e-1),
            "rated_flow": (1e-6, 1e-1),
            "rated_drop": (1e5, 350e5),
            "valve_frequency": (20.0, 300.0),
            "valve_damping": (0.3, 1.5),
            "leakage": (0.0, 1e-9),
            "smoothing_pressure": (1e2, 1e6),
        }
        for name, (lo, hi) in ranges.items():
            check_number(self, name, getattr(self, name), lo, hi)
        if self.rod_diameter >= self.bore_diameter:
            raise ParameterError(
                self, "rod_diameter", self.rod_diameter, f"must be < bore_diameter = {self.bore_diameter!r} [m]"
            )
        if self.return_pressure >= self.supply_pressure:
            raise ParameterError(
                self,
                "return_pressure",
                self.return_pressure,
                f"must be < supply_pressure = {self.supply_pressure!r} [Pa]",
            )

    @property
    def area_cap(self) -> float:
        """Piston area on the cap side ``A_A`` [m^2]."""
        return math.pi * self.bore_diameter**2 / 4

    @property
    def area_rod(self) -> float:
        """Annulus area on the rod side ``A_B`` [m^2]."""
        return math.pi * (self.bore_diameter**2 - self.rod_diameter**2) / 4

    @property
    def flow_gain(self) -> float:
        """Orifice coefficient per edge ``K = Q_n / sqrt(dp_n / 2)`` [m^3/(s sqrt(Pa))]."""
        return self.rated_flow / math.sqrt(self.rated_drop / 2)
