"""Simulation layer: plants, references, the sampled-data simulator, results, identification.

It builds on :mod:`stewart_pin.model` and never on the controllers: the
simulator owns the small protocol it calls on a controller
(:class:`~stewart_pin.simulation.simulator.Controller`).
"""

from __future__ import annotations

from .simulator import Controller, Sensor, leg_reference, simulate

__all__ = ["Controller", "Sensor", "leg_reference", "simulate"]
