"""Errors: one root per layer, a fitting builtin, data attributes, and pickling across processes."""

from __future__ import annotations

import inspect
import pickle
import re
from pathlib import Path

import numpy as np
import pytest
import stewart_pin.analysis.scenario as scenario_module
import stewart_pin.control.errors as control_errors
from stewart_pin.control import ControlError

import stewart_pin.errors as model_errors
from stewart_pin.errors import StewartError

ROOT = Path(__file__).resolve().parents[1]

# one instance of every error class, built with representative data
SAMPLES = [
    model_errors.InputError("q", "contains NaN or inf"),
    model_errors.MissingExtraError("pandas", "pandas"),
    model_errors.ParameterError("StewartGeometry", "base_radius", -1.0, "must be a finite number > 0"),
    model_errors.StrokeLimitError(3, 1.7, 1.12, 1.62),
    model_errors.JointLimitError(2, "universal joint x", 0.9, 0.7),
    model_errors.SingularityError(3e7, 1e6),
    model_errors.ForwardKinematicsError(1e-3, 50, np.full(6, 1.4), "no descent direction"),
    model_errors.URDFError("a.urdf", "link base", "missing inertial"),
    model_errors.UnsafeURDFError("a.urdf", "", "declares a DOCTYPE"),
    model_errors.SimulationError("diverged", 1.25, state=np.arange(3.0), partial={"samples": 125}),
    model_errors.WorkspaceError("outside"),
    control_errors.GainError("SlidingGains.Phi", -1.0, "a finite number > 0"),
    control_errors.ControlInputError("lengths: wrong shape"),
    control_errors.ControllerStateError(0.5, "u"),
    control_errors.UnknownControllerError("nope"),
    control_errors.RegistryError("taken"),
    control_errors.CallOrderError("x1_rate"),
]


def _classes(module) -> list[type]:
    return [
        c
        for _, c in inspect.getmembers(module, inspect.isclass)
        if issubclass(c, BaseException) and c.__module__ == module.__name__
    ]


def test_every_error_class_has_a_sample():
    have = {type(e) for e in SAMPLES}
    for module in (model_errors, control_errors):
        for cls in _classes(module):
            if cls not in (StewartError, ControlError):
                assert cls in have, f"{cls.__name__} has no pickling sample"


@pytest.mark.parametrize("err", SAMPLES, ids=lambda e: type(e).__name__)
def test_errors_pickle_with_message_and_data(err):
    back = pickle.loads(pickle.dumps(err))
    assert type(back) is type(err)
    assert str(back) == str(err)
    for key, value in vars(err).items():
        got = getattr(back, key)
        if isinstance(value, np.ndarray):
            np.testing.assert_array_equal(got, value)
        else:
            assert got == value, key


@pytest.mark.parametrize("err", SAMPLES, ids=lambda e: type(e).__name__)
def test_errors_derive_from_their_root_and_a_builtin(err):
    root = StewartError if isinstance(err, StewartError) else ControlError
    assert isinstance(err, root)
    builtin_bases = [
        b
        for b in type(err).__mro__
        if b.__module__ in ("builtins", "numpy.linalg") and b not in (Exception, BaseException, object)
    ]
    assert builtin_bases or type(err) in (model_errors.WorkspaceError,), type(err)


def test_no_bare_builtin_errors_are_raised_in_the_package():
    pattern = re.compile(r"raise (ValueError|TypeError|RuntimeError|KeyError|IndexError|ArithmeticError)\(")
    offenders = []
    for folder in ("stewart_pin", "control", "analysis"):
        for path in (ROOT / folder).rglob("*.py"):
            for n, line in enumerate(path.read_text().splitlines(), 1):
                if pattern.search(line):
                    offenders.append(f"{path.relative_to(ROOT)}:{n}: {line.strip()}")
    assert offenders == []


def test_parameter_errors_name_the_field_and_are_value_errors():
    import stewart_pin as sp

    with pytest.raises(model_errors.ParameterError, match=r"HydraulicActuator\.K_sv") as info:
        sp.HydraulicActuator(K_sv=-1.0)
    assert isinstance(info.value, ValueError) and info.value.field == "K_sv"
    with pytest.raises(model_errors.ParameterError, match=r"Sensor\.noise"):
        sp.Sensor(noise=float("nan"))
    with pytest.raises(model_errors.ParameterError, match=r"Sine\.frequency"):
        sp.Sine(0.01, 0.0)
    with pytest.raises(model_errors.ParameterError, match=r"HydraulicParameters\.supply_pressure"):
        sp.HydraulicParameters(supply_pressure=1e9)


def test_scenario_errors_pickle():
    err = scenario_module.ScenarioError("duration", "must be > 0")
    assert isinstance(err, StewartError)
    assert str(pickle.loads(pickle.dumps(err))) == str(err)
