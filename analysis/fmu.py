"""A rig's plant as an FMI 2.0 co-simulation FMU (the ``fmu`` extra: pythonfmu builds it, fmpy runs it).

``build_fmu(scenario, "plant.fmu")`` packs :mod:`.fmu_slave` with ``plant.toml``: the scenario's
rig (its geometry, or a copy of its URDF/MJCF file), plant, payload, valve-gain error, friction
factor and RK4 steps. In a tool (Simulink through an FMU block, OpenModelica, fmpy) the FMU is
the package's plant: six valve commands [V] in, leg lengths [m] and rates [m/s] and the platform
pose out; each communication step holds the commands as the package's simulator holds them over
a control period, so an FMU stepped at the control period reproduces ``simulate()`` under the
same commands (``tests/test_fmu.py``: to 1e-9 m on both plants).
"""

from __future__ import annotations

import shutil
import tempfile
from pathlib import Path
from typing import Any

import tomli_w

from stewart_pin.atomic import atomic_path
from stewart_pin.errors import StewartError
from stewart_pin.simulation.plants import Plant, RigErrors, default_plants

from .scenario import Scenario, load_scenario, scenario_to_dict

__all__ = ["FMUError", "build_fmu", "plant_from_file", "plant_data", "SLAVE"]

#: The slave's source file, copied into every FMU.
SLAVE = Path(__file__).with_name("fmu_slave.py")
#: What ``plant.toml`` keeps of a scenario.
PLANT_KEYS = ("name", "plant", "payload_mass", "ksv_error", "friction_scale", "steps_per_sample", "rig")


class FMUError(StewartError):
    """An FMU that cannot be built (pythonfmu missing, a scenario the plant alone cannot carry)."""


def plant_data(s: Scenario) -> tuple[dict[str, Any], Path | None]:
    """``plant.toml``'s data for a scenario, and the platform file to pack beside it (``None``: a geometry rig).

    Raises:
        FMUError: The scenario has an arm, a disturbance, events or a payload step (the FMU is the plant alone).
    """
    extra = [
        k
        for k, present in (
            ("[arm]", s.arm is not None),
            ("[disturbance]", s.disturbance is not None),
            ("[[event]]", bool(s.events)),
            ("[payload_step]", s.payload_step is not None),
        )
        if present
    ]
    if extra:
        raise FMUError(f"the FMU is the rig's plant alone; scenario {s.name!r} has {', '.join(extra)}: remove it")
    data = {k: v for k, v in scenario_to_dict(s).items() if k in PLANT_KEYS}
    platform_file = s.rig.file
    if platform_file is not None:
        rig = dict(data["rig"])
        key = "urdf" if s.rig.urdf is not None else "mjcf"
        rig[key] = Path(platform_file).name  # packed beside plant.toml, read relative to it
        data["rig"] = rig
    return data, None if platform_file is None else Path(platform_file)


def plant_from_file(path: str | Path) -> tuple[Plant, int | None]:
    """The plant ``plant.toml`` describes, and its fixed RK4 steps per step (``None``: from the step size)."""
    s = load_scenario(path)
    platform = s.rig.platform(s.payload_mass)
    plant = default_plants.get(s.plant).from_rig(s.rig, platform, RigErrors(s.ksv_error, s.friction_scale), None)
    return plant, None if s.steps_per_sample == "auto" else int(s.steps_per_sample)


def build_fmu(s: Scenario, dest: str | Path) -> Path:
    """Write the scenario's plant as a co-simulation FMU at ``dest`` (replaced atomically); returns the path.

    Raises:
        FMUError: pythonfmu is not installed, or the scenario carries more than the plant.
    """
    try:
        from pythonfmu import FmuBuilder
    except ImportError as exc:  # an optional extra
        raise FMUError("building an FMU needs pythonfmu: pip install 'stewart-pin[fmu]'") from exc
    data, platform_file = plant_data(s)
    dest = Path(dest)
    with tempfile.TemporaryDirectory(prefix="stewart-pin-fmu-") as tmp:
        work = Path(tmp)
        script = work / SLAVE.name
        shutil.copy2(SLAVE, script)
        (work / "plant.toml").write_text(tomli_w.dumps(data))
        files = [work / "plant.toml"]
        if platform_file is not None:
            shutil.copy2(platform_file, work / platform_file.name)
            files.append(work / platform_file.name)
        built = FmuBuilder.build_FMU(script, dest=work / "out" / "StewartPinPlant.fmu", project_files=files)
        with atomic_path(dest) as part:
            shutil.copyfile(built, part)
    return dest
