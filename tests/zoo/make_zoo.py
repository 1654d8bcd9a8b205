"""Writes the rig zoo: four whole scenario files, from a 0.2 m bench hexapod to a 2 m cockpit.

``python tests/zoo/make_zoo.py`` rewrites ``tests/zoo/*.toml``. Each rig is the reference
machine scaled: lengths by ``s``, masses by ``m``; the actuator (``K_sv``, ``C_A``, ``M_A``,
friction) in proportion to the moving mass, the cylinder area too (so the stall force per kg
stays), the dead volume with the area and the length, the rated flow with the area and the
motion's speed. The motion is the paper's cue with its translations scaled by ``s``, or, for
the shaker, a fast small one. The files are what a user would write; nothing here is read
by the package.
"""

from __future__ import annotations

import math
from pathlib import Path

import tomli_w

HERE = Path(__file__).resolve().parent
REF_MASS = 541.0  # the reference rig's moving mass [kg] (platform, payload, legs)


def paper_motion(s: float) -> dict:
    deg = math.radians
    return {
        "ramp_time": 1.0,
        "x": [{"amplitude": 0.03 * s, "frequency": 0.4}],
        "y": [{"amplitude": 0.02 * s, "frequency": 0.3, "phase": 1.0}],
        "z": [{"amplitude": 0.05 * s, "frequency": 0.5}],
        "roll": [{"amplitude": deg(3.0), "frequency": 0.6, "phase": 0.5}],
        "pitch": [{"amplitude": deg(5.0), "frequency": 0.3}],
        "yaw": [{"amplitude": deg(4.0), "frequency": 0.25, "phase": 2.0}],
    }


def rig(name: str, s: float, m: float, payload: float, platform: float, speed: float, valve_hz: float = 100.0) -> dict:
    """A scenario's rig tables: the reference scaled by ``s`` (length), ``m`` (leg and platform masses)."""
    g = {
        "base_radius": 1.0 * s,
        "platform_radius": 0.6 * s,
        "home_height": 1.2 * s,
        "stroke_min": 1.12 * s,
        "stroke_max": 1.62 * s,
        "platform_mass": platform,
        "platform_plate_radius": 0.7 * s,
        "platform_thickness": 0.08 * s,
        "payload_mass": payload,
        "payload_size": [0.8 * s, 0.8 * s, 0.4 * s],
        "payload_height": 0.24 * s,
        "cross_mass": 0.5 * m,
        "cylinder_mass": 15.0 * m,
        "cylinder_length": 1.0 * s,
        "cylinder_radius": 0.06 * s,
        "rod_mass": 8.0 * m,
        "rod_length": 0.9 * s,
        "rod_radius": 0.025 * s,
        "base_plate_radius": 1.15 * s,
    }
    moving = platform + payload + 6 * (0.5 + 15.0 + 8.0) * m
    M = moving / REF_MASS  # actuator scale: force per kg moved stays the reference's
    a = {
        "M_A": 5.0 * M,
        "C_A": 4000.0 * M,
        "K_sv": 2000.0 * M,
        "viscous_friction": 500.0 * M,
        "coulomb_friction": 200.0 * M,
    }
    h = {
        "bore_diameter": 0.100 * math.sqrt(M),
        "rod_diameter": 0.056 * math.sqrt(M),
        "dead_volume": 8.0e-4 * M * s,
        "rated_flow": 1.0e-3 * M * speed,
        "leakage": 2.0e-13 * M,
        "valve_frequency": valve_hz,
    }
    return {"rig_name": name, "geometry": g, "actuator": a, "hydraulics": h}


def scenario(name: str, note: str, rig_tables: dict, motion: dict, dt: float = 0.01, duration: float = 10.0) -> str:
    data = {"name": name, "duration": duration, "dt": dt, "transient": 1.0, **rig_tables, "motion": motion}
    return f"# {note}\n# Written by tests/zoo/make_zoo.py.\n" + tomli_w.dumps(data)


ZOO = {
    "bench": (
        "A 0.2 m bench hexapod carrying 2.5 kg: the reference scaled by 0.2 in length, 1/100 in mass.",
        rig("bench", 0.2, 0.01, 2.5, 1.5, 0.4),
        paper_motion(0.2),
    ),
    "reference": (
        "The reference rig written out as a whole file (the built-in paper scenario).",
        rig("reference-file", 1.0, 1.0, 250.0, 150.0, 1.0),
        paper_motion(1.0),
    ),
    "shaker": (
        "A fast shaker table: 0.5 m, 60 kg, 2-3 Hz cues of a few mm, a 200 Hz valve.",
        rig("shaker", 0.5, 0.25, 60.0, 37.5, 2.0, valve_hz=200.0),
        {
            "ramp_time": 0.5,
            "x": [{"amplitude": 0.008, "frequency": 2.0}],
            "z": [{"amplitude": 0.010, "frequency": 2.5}],
            "roll": [{"amplitude": math.radians(1.0), "frequency": 3.0, "phase": 0.5}],
        },
        0.01,
    ),
    "cockpit": (
        "A 2 m motion-simulator cockpit moving about 2.9 t: the reference scaled by 2 in length, 5 in mass.",
        rig("cockpit", 2.0, 5.0, 1500.0, 750.0, 4.0),
        paper_motion(2.0),
    ),
}

if __name__ == "__main__":
    for key, (note, tables, motion, *dt) in ZOO.items():
        (HERE / f"{key}.toml").write_text(scenario(key, note, tables, motion, *dt))
        print("wrote", HERE / f"{key}.toml")
