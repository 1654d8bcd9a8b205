"""Hostile inputs: whatever a user or a file throws at the package, the answer is a result or one of its own errors.

Each property test draws inputs that are mostly wrong (types, ranges, structure) and asserts the only
exceptions are the package's (``StewartError``, ``ControlError``): no ``KeyError``, ``TypeError`` or
``AttributeError`` escapes, nothing hangs. A test also checks that enough draws reach each outcome.
"""

from __future__ import annotations

import math

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from stewart_pin.analysis.scenario import RIG_KEYS, ScenarioError, scenario_from_dict
from stewart_pin.control import ControlError

import stewart_pin as sp

KEYS = [
    "name",
    "duration",
    "dt",
    "transient",
    "payload_mass",
    "nominal_payload_mass",
    "plant",
    "nominal",
    "ksv_error",
    "friction_scale",
    "sensor_noise",
    "seed",
    "motion",
    "disturbance",
    "payload_step",
    "washout",
    *RIG_KEYS,
    "bogus",
]
values = st.recursive(
    st.none()
    | st.booleans()
    | st.integers(-(10**6), 10**6)
    | st.floats(allow_nan=True, allow_infinity=True)
    | st.text(max_size=8)
    | st.sampled_from(["paper", "linear", "hydraulic", "reference", "auto", "z", "x"]),
    lambda inner: (
        st.lists(inner, max_size=3)
        | st.dictionaries(
            st.sampled_from(KEYS + ["z", "amplitude", "frequency", "K_sv", "base_radius", "supply_pressure"]),
            inner,
            max_size=4,
        )
    ),
    max_leaves=8,
)
documents = st.dictionaries(st.sampled_from(KEYS), values, max_size=6)

OUTCOMES: dict[str, int] = {"ok": 0, "refused": 0}


@settings(max_examples=400, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(documents)
def test_any_scenario_document_is_a_scenario_or_a_scenario_error(doc):
    try:
        scenario_from_dict(doc, "fuzz")
        OUTCOMES["ok"] += 1
    except (ScenarioError, sp.StewartError, ControlError):
        OUTCOMES["refused"] += 1


def test_the_scenario_fuzz_reached_both_outcomes():
    # run after the property test in this module: most documents are refused, some must pass
    if OUTCOMES["ok"] + OUTCOMES["refused"] == 0:  # the property test ran in another worker (xdist): run it here
        test_any_scenario_document_is_a_scenario_or_a_scenario_error()
    assert OUTCOMES["refused"] > 100 and OUTCOMES["ok"] > 0, OUTCOMES


def _mutations():
    from stewart_pin.model.urdf_writer import generate_urdf

    text = generate_urdf()
    return st.tuples(
        st.integers(0, len(text) - 1),
        st.integers(0, 40),
        st.sampled_from(["", "<", ">", '"', "nan", "-1", "&amp;", "<!ENTITY a 'b'>", "]]>", "\x00", "é", "0 0"]),
    ).map(lambda m: text[: m[0]] + m[2] + text[m[0] + m[1] :])


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(_mutations())
def test_any_mutilated_urdf_loads_or_is_refused_by_the_package(text):
    from stewart_pin.model.urdf_loader import parse_urdf

    try:
        desc = parse_urdf(text, "fuzz.urdf")
        sp.StewartPlatform(desc)
    except sp.StewartError:
        pass


def _mjcf_mutations():
    import tempfile
    from pathlib import Path

    from stewart_pin.model.mjcf_writer import write_mjcf

    with tempfile.TemporaryDirectory() as d:
        text = write_mjcf(Path(d) / "reference.xml").read_text(encoding="utf-8")
    return st.tuples(
        st.integers(0, len(text) - 1),
        st.integers(0, 40),
        st.sampled_from(
            [
                "",
                "<",
                ">",
                '"',
                "nan",
                "-1",
                "1e999",
                "-5",
                "&amp;",
                "<!ENTITY a 'b'>",
                "<include file='x'/>",
                "<weld body1='a' body2='b'/>",
                "<body>",
                "</body>",
                "'",
                "\x00",
                "é",
                "0 0",
            ]
        ),  # fmt: skip
    ).map(lambda m: text[: m[0]] + m[2] + text[m[0] + m[1] :])


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(_mjcf_mutations())
def test_any_mutilated_mjcf_loads_or_is_refused_by_the_package(text):
    """MJCF through the same gate as URDF: every mutant loads or is a StewartError (never a crash or another error)."""
    import tempfile

    with tempfile.TemporaryDirectory() as d:
        path = f"{d}/fuzz.xml"
        with open(path, "w", encoding="utf-8", errors="surrogatepass") as fh:
            fh.write(text)
        try:
            sp.StewartPlatform.from_mjcf(path)
        except sp.StewartError:
            pass


@settings(
    max_examples=120, deadline=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture]
)
@given(
    argv=st.lists(
        st.sampled_from(
            [
                "compare",
                "sweep",
                "info",
                "urdf",
                "identify",
                "--scenario",
                "nope",
                "--controllers",
                "../x",
                "--param",
                "payload_mass=a",
                "=",
                "--set",
                "base_radius=-1",
                "--out",
                "/proc/x",
                "--urdf",
                "/nonexistent",
                "--workers",
                "0",
                "-1",
                "--magnify",
                "nan",
                "--legs",
                "9",
                "--samples",
                "1",
                "--mjcf",
                "--ablation",
                "--gains",
                "/dev/zero",
                "tune",
                "--trials",
                "99999999",
                "--train",
                "decompose",
                "",
                "--plant",
                "hydraulic",
            ]
        ),
        max_size=6,
    )
)
def test_any_command_line_is_done_or_one_line_with_status_2(argv, capsys, tmp_path, monkeypatch):
    from stewart_pin.analysis.cli import main

    monkeypatch.chdir(tmp_path)
    if "compare" in argv or "sweep" in argv or "identify" in argv or "tune" in argv or "decompose" in argv:
        argv = [*argv, "--no-progress"]
        if not any(a.startswith("--scenario") for a in argv):
            return  # a full default run is the main job, tested elsewhere; the fuzz is about refusals
    code = main(argv)
    err = capsys.readouterr().err.strip().splitlines()
    assert code in (0, 1, 2)
    if not argv:  # a bare command: the usage, status 2
        assert code == 2 and err[0].startswith("usage: stewart-pin")
    elif code == 2:
        assert len(err) >= 1 and err[-1].startswith("stewart-pin: error: ") and "Traceback" not in "\n".join(err)


def test_numbers_in_messages_are_finite_or_named():
    with pytest.raises(sp.ParameterError, match="payload_mass"):
        sp.StewartGeometry(payload_mass=math.nan)
