"""Figures in the documents' prose bound to their sources (``benchmarks/prose.py``): each holds, and the rule bites."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import pytest

BENCH = Path(__file__).resolve().parents[1] / "benchmarks"
sys.path.insert(0, str(BENCH))
import prose  # noqa: E402


def test_every_bound_figure_of_the_documents_is_its_source():
    bad = prose.stale()
    assert not bad, "\n".join(f"{f}: the source gives {w}" for f, w in bad) + "\nrun python benchmarks/prose.py --write"
    assert len(prose.figures()) >= 100  # the documents' figures are bound, not a token few


@pytest.fixture
def sources(tmp_path):
    (tmp_path / "mutation").mkdir()
    (tmp_path / "anchors.json").write_text(json.dumps({"cases": {"paper/linear": {
        "controllers": {"smc-fan": {"rms_error_m": 0.0002816, "psi_nrmse": None}, "smc": {"rms_error_m": 0.006251}},
        "constant": {"psi_skill": 1.0}}}}))  # fmt: skip
    (tmp_path / "records.json").write_text(json.dumps({"main_job": {"figures": {"warm_s": 4.146}}}))
    rows = [{"fate": "killed"}] * 3 + [{"fate": "survived"}, {"fate": "timeout"}]
    (tmp_path / "mutation" / "m.json").write_text(json.dumps({"rows": rows}))
    return prose.Sources(tmp_path / "anchors.json", tmp_path / "records.json", tmp_path / "mutation")


def _doc(tmp_path: Path, text: str) -> Path:
    p = tmp_path / "doc.md"
    p.write_text(text, encoding="utf-8")
    return p


RMS = '1e3 * anchor("paper/linear", "smc-fan", "rms_error_m")'


@pytest.mark.parametrize(
    ("written", "ok"),
    [
        ("0.28", True),
        ("0.3", True),
        ("0.282", True),
        ("0.29", False),
        ("0.2816", True),
        ("0.2817", False),
        ("0", True),
        ("2.816e-1", True),
        ("2.9e-1", False),
        ("28.16e-2", True),
    ],
)
def test_a_figure_holds_within_half_its_last_digit(sources, tmp_path, written, ok):
    """0.2816 mm is "0.28", "0.3" and "0.282"; "0.29" or "0.2817" is a typed figure that drifted."""
    doc = _doc(tmp_path, f"smc-fan tracks at {written}<!--= {RMS} --> mm.")
    (f,) = prose.figures([doc])
    assert f.text == written and f.line == 1
    assert prose.holds(f, sources)[0] is ok


def test_ratios_rounding_records_and_mutation_counts(sources, tmp_path):
    text = (
        '22<!--= anchor("paper/linear", "smc", "rms_error_m") / anchor("paper/linear", "smc-fan", "rms_error_m") --> x, '
        '20<!--= round(22.2, -1) -->, 4.15<!--= record("main_job", "warm_s") --> s, '
        '4<!--= mutation("m", "killed") --> of 5<!--= mutation("m", "mutants") -->, '
        '7.8e4<!--= 78412 --> N s/m, skill 1.00<!--= anchor("paper/linear", "constant", "psi_skill") -->'
    )
    figs = prose.figures([_doc(tmp_path, text)])
    assert [f.text for f in figs] == ["22", "20", "4.15", "4", "5", "7.8e4", "1.00"]
    # a range's dash is no sign; a minus after a space or a bracket is
    rng = prose.figures(
        [_doc(tmp_path, "0.26<!--= 0.26 -->-0.46<!--= 0.46 --> mm, -20<!--= -20 --> %, (-3<!--= -3 -->)")]
    )
    assert [f.text for f in rng] == ["0.26", "0.46", "-20", "-3"]
    assert all(prose.holds(f, sources)[0] for f in figs)  # a timeout is a killed mutant, as the runner counts it
    assert not prose.holds(prose.Figure(tmp_path, 1, "7.9e4", "78412"), sources)[0]


def test_the_syntax_shown_in_code_is_no_figure(sources, tmp_path):
    """An example in backticks or a fenced block is shown, not bound: neither checked nor rewritten."""
    text = "write `0.29<!--= anything(...) -->` like this\n```\n0.29<!--= 1 +\n```\nand 0.28<!--= 0.28 -->\n"
    doc = _doc(tmp_path, text)
    assert [f.text for f in prose.figures([doc])] == ["0.28"]
    assert prose.write([doc], sources) == 0 and doc.read_text(encoding="utf-8") == text


def test_write_rewrites_only_the_stale_figures_at_their_own_precision(sources, tmp_path):
    text = f"a 0.29<!--= {RMS} --> mm run, a 0.28<!--={RMS}--> mm one, 9.1e4<!--= 78412 -->, plain 0.29 mm\n"
    doc = _doc(tmp_path, text)
    assert prose.write([doc], sources) == 2
    assert doc.read_text(encoding="utf-8") == text.replace("0.29<!--= ", "0.28<!--= ").replace("9.1e4", "7.8e4")
    assert prose.stale([doc], sources) == []


@pytest.mark.parametrize(
    ("source", "says"),
    [
        ('anchor("paper/linear", "pid", "rms_error_m")', "no anchor 'paper/linear' / 'pid'"),
        ('anchor("paper/linear", "smc-fan", "psi_nrmse")', "not a number"),
        ('record("main_job", "cold_s")', "no record 'main_job' figure 'cold_s'"),
        ('mutation("m", "alive")', "'killed' or 'mutants'"),
        ('mutation("none", "killed")', "no mutation record none.json"),
        ('__import__("os").getcwd()', "is not allowed"),
        ("1 +", "not an expression"),
        ('"text"', "not a finite number"),
        ("1e999", "not a finite number"),
        ("1 / (2 - 2)", "division by zero"),
        ("min()", "expected at least 1 argument"),
    ],
)
def test_a_source_that_cannot_be_read_is_an_error_naming_it(sources, tmp_path, source, says):
    (f,) = prose.figures([_doc(tmp_path, f"x 1<!--= {source} -->")])
    with pytest.raises(prose.ProseError, match=says.replace("(", r"\(").replace(".", r"\.")):
        prose.holds(f, sources)


def test_the_command_lists_stale_figures_and_fails(sources, tmp_path, monkeypatch, capsys):
    doc = _doc(tmp_path, f"x 0.29<!--= {RMS} -->")
    monkeypatch.setattr(prose, "DOCUMENTS", (doc,))
    monkeypatch.setattr(prose, "ROOT", tmp_path)
    monkeypatch.setattr(prose, "Sources", lambda: sources)
    assert prose.main([]) == 1
    assert "doc.md:1: 0.29 <- " in capsys.readouterr().out
    assert prose.main(["--write"]) == 0 and prose.main([]) == 0


def test_sums_line_numbers_and_the_sign_of_a_zero(sources, tmp_path):
    """``+`` adds (a sum of two sources holds only as their sum); a figure's line counts every newline
    before it, one at the document's very start included; a negative value that rounds to zero is
    written "0.00", not "-0.00"."""
    doc = _doc(tmp_path, "\n\nthe two: 4.43<!--= 0.28 + 4.146 + 0.004 -->\n")
    (f,) = prose.figures([doc])
    assert f.line == 3 and prose.holds(f, sources)[0]
    assert not prose.holds(prose.Figure(doc, 3, "4.43", "0.28 - 4.146"), sources)[0]
    assert prose.as_written(-0.001, "0.00") == "0.00" and prose.as_written(-0.006, "0.00") == "-0.01"


def test_the_commands_help_and_its_status_on_a_source_it_cannot_read(sources, tmp_path, monkeypatch, capsys):
    """``--help`` opens with what the tool does; a source it cannot read is exit status 2 and one line."""
    with pytest.raises(SystemExit):
        prose.main(["--help"])
    assert "Figures in the documents' prose, each bound to its source" in capsys.readouterr().out
    monkeypatch.setattr(prose, "DOCUMENTS", (_doc(tmp_path, 'x 1<!--= record("main_job", "none") -->'),))
    monkeypatch.setattr(prose, "Sources", lambda: sources)
    assert prose.main([]) == 2
    assert capsys.readouterr().err.startswith("prose.py: error: no record 'main_job' figure 'none'")


def test_unbound_lists_the_figures_with_a_unit_that_name_no_source(tmp_path, capsys, monkeypatch):
    """What ``--unbound`` lists: a figure with a unit in a sentence that names no source, not one that does,
    nor one in code, in a table or in a generated block (their generators write those)."""
    text = (
        "a 250 kg payload tracked at 0.28<!--= 0.28 --> mm and `3 mm` in code,\n| 4 mm | in a table |\n"
        "<!-- records:x -->\n5 mm\n<!-- /records:x -->\nand 1.5 % at last\n"
    )
    doc = _doc(tmp_path, text)
    assert [(line, fig) for _, line, fig in prose.unbound([doc])] == [(1, "250 kg"), (6, "1.5 %")]
    monkeypatch.setattr(prose, "DOCUMENTS", (doc,))
    monkeypatch.setattr(prose, "ROOT", tmp_path)
    assert prose.main(["--unbound"]) == 0
    assert capsys.readouterr().out.splitlines() == [
        "doc.md:1: 250 kg",
        "doc.md:6: 1.5 %",
        "2 figures with a unit name no source",
    ]
