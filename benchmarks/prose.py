"""Figures in the documents' prose, each bound to its source: ``NUMBER<!--= EXPRESSION -->``.

A figure written in a sentence is followed at once by an HTML comment (which a rendered page
does not show) saying where it comes from: an arithmetic expression (``+ - * /``, ``round``,
``abs``, ``min``, ``max``) over the figures of record,

- ``anchor(CASE, CONTROLLER, METRIC)``: ``tests/anchors.json`` (``python tests/anchors.py --write``;
  ``CONTROLLER`` ``"constant"`` is the case's best constant estimate);
- ``record(NAME, FIGURE)``: ``benchmarks/records.json`` (``python benchmarks/records.py --run NAME``);
- ``mutation(NAME, "killed" | "mutants")``: ``benchmarks/mutation/NAME.json`` (``benchmarks/mutation.py``).

For example ``0.28<!--= 1e3 * anchor("paper/linear", "smc-fan", "rms_error_m") --> mm``.
A figure holds when it is its source rounded to the figure's own last digit ("0.28" to 0.01,
"550" to 1, "7.8e4" to 1e3; ``round(x, -1)`` in the expression for a figure rounded to tens).

Usage:
    python benchmarks/prose.py            # list every figure that is not its source (exit 1 if any)
    python benchmarks/prose.py --write    # rewrite each such figure from its source, at its own precision
    python benchmarks/prose.py --unbound  # list the figures with a unit that name no source (to bind or leave)

``tests/test_prose.py`` runs the check on :data:`DOCUMENTS`.
"""

from __future__ import annotations

import argparse
import ast
import json
import math
import re
import sys
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from decimal import ROUND_HALF_EVEN, Decimal
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
ANCHORS = ROOT / "tests" / "anchors.json"
RECORDS = ROOT / "benchmarks" / "records.json"
MUTATION = ROOT / "benchmarks" / "mutation"

#: The documents whose prose figures are bound (every ``NUMBER<!--= ... -->`` in them is checked).
DOCUMENTS = tuple(
    [ROOT / "README.md"] + sorted((ROOT / "docs").glob("*.md"))
)  # fmt: skip

#: A bound figure's comment, on its own.
COMMENT = re.compile(r"<!--=.*?-->", flags=re.S)
#: A bound figure: a number (decimals, exponent; a sign unless it follows a word, a number or a comment,
#: as in "0.26-0.46"), then the comment naming its source.
FIGURE = re.compile(r"((?:(?<![\w.>)\]-])-)?(?<![\w.])\d+(?:\.\d+)?(?:e[-+]?\d+)?)<!--=\s*(.*?)\s*-->", flags=re.S)


class ProseError(ValueError):
    """A bound figure whose source cannot be read: a bad expression, an unknown case, record or field."""


@dataclass(frozen=True)
class Figure:
    """One bound figure of a document."""

    document: Path
    line: int
    text: str  #: the number as written
    source: str  #: its expression

    def __str__(self) -> str:
        return f"{self.document.relative_to(ROOT)}:{self.line}: {self.text} <- {self.source}"


class Sources:
    """The figures of record the expressions read, loaded once."""

    def __init__(self, anchors: Path = ANCHORS, records: Path = RECORDS, mutation: Path = MUTATION) -> None:
        self._anchors = json.loads(anchors.read_text(encoding="utf-8"))["cases"]
        self._records = json.loads(records.read_text(encoding="utf-8"))
        self._mutation = mutation

    def anchor(self, case: str, controller: str, metric: str) -> float:
        try:
            rows = self._anchors[case]
            value = (rows["constant"] if controller == "constant" else rows["controllers"][controller])[metric]
        except (KeyError, TypeError) as exc:
            raise ProseError(f"no anchor {case!r} / {controller!r} / {metric!r} in {ANCHORS.name}") from exc
        if not isinstance(value, (int, float)):
            raise ProseError(f"anchor {case!r} / {controller!r} / {metric!r} is {value!r}, not a number")
        return float(value)

    def record(self, name: str, figure: str) -> float:
        try:
            return float(self._records[name]["figures"][figure])
        except KeyError as exc:
            raise ProseError(f"no record {name!r} figure {figure!r} in {RECORDS.name}") from exc

    def mutation(self, name: str, what: str) -> float:
        path = self._mutation / f"{name}.json"
        if not path.is_file():
            raise ProseError(f"no mutation record {path.name}")
        rows = json.loads(path.read_text(encoding="utf-8"))["rows"]
        if what == "mutants":
            return float(len(rows))
        if what == "killed":
            return float(sum(r["fate"] != "survived" for r in rows))
        raise ProseError(f"mutation({name!r}, {what!r}): the second argument is 'killed' or 'mutants'")

    def functions(self) -> dict[str, Callable[..., float]]:
        return {"anchor": self.anchor, "record": self.record, "mutation": self.mutation,
                "round": round, "abs": abs, "min": min, "max": max}  # fmt: skip


_OPERATORS: dict[type, Callable[[float, float], float]] = {
    ast.Add: lambda a, b: a + b,
    ast.Sub: lambda a, b: a - b,
    ast.Mult: lambda a, b: a * b,
    ast.Div: lambda a, b: a / b,
}


def evaluate(source: str, sources: Sources) -> float:
    """The value of a figure's expression (only numbers, strings, ``+ - * /`` and the named functions)."""
    try:
        tree = ast.parse(source, mode="eval")
    except SyntaxError as exc:
        raise ProseError(f"{source!r} is not an expression: {exc.msg}") from exc
    functions = sources.functions()

    def value(node: ast.AST) -> Any:
        if isinstance(node, ast.Constant) and isinstance(node.value, (int, float, str)):
            return node.value
        if isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.USub):
            return -value(node.operand)
        if isinstance(node, ast.BinOp) and type(node.op) in _OPERATORS:
            return _OPERATORS[type(node.op)](value(node.left), value(node.right))
        if isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and node.func.id in functions:
            if node.keywords:
                raise ProseError(f"{source!r}: no keyword arguments")
            return functions[node.func.id](*[value(a) for a in node.args])
        raise ProseError(f"{source!r}: {ast.unparse(node)!r} is not allowed in a figure's source")

    try:
        out = value(tree.body)
    except ProseError:
        raise
    except (ArithmeticError, TypeError, ValueError) as exc:  # 1 / 0, min() of nothing, "a" * 2.5
        raise ProseError(f"{source!r}: {exc}") from exc
    if isinstance(out, str) or not math.isfinite(float(out)):
        raise ProseError(f"{source!r} gives {out!r}, not a finite number")
    return float(out)


#: Code in Markdown: a fenced block or an inline span, where a figure's syntax is shown, not used.
CODE = re.compile(r"```.*?```|`[^`]*`", flags=re.S)


def _bound(text: str) -> list[re.Match[str]]:
    """The bound figures of a text, outside its code (an example of the syntax in backticks is none)."""
    masked = CODE.sub(lambda m: " " * len(m.group(0)), text)  # same positions, no code to match in
    return list(FIGURE.finditer(masked))


def figures(documents: Iterable[Path] | None = None) -> list[Figure]:
    """Every bound figure of the documents, in order."""
    out = []
    for doc in DOCUMENTS if documents is None else documents:
        text = doc.read_text(encoding="utf-8")
        for m in _bound(text):
            out.append(Figure(doc, text.count("\n", 0, m.start()) + 1, m.group(1), m.group(2)))
    return out


def _exponent(text: str) -> int:
    """The power of ten of a number's last written digit ("0.28" -> -2, "550" -> 0, "7.8e4" -> 3)."""
    exp = Decimal(text).as_tuple().exponent
    assert isinstance(exp, int)
    return exp


def as_written(value: float, like: str) -> str:
    """``value`` written as ``like`` is: to its last digit, in its notation."""
    exp = _exponent(like)
    if "e" in like:
        mantissa, power = like.split("e")
        p = int(power)
        return f"{as_written(value / 10.0**p, mantissa)}e{power}" if p else as_written(value, mantissa)
    q = Decimal(repr(value)).quantize(Decimal(1).scaleb(exp), rounding=ROUND_HALF_EVEN)
    s = f"{q:f}"
    return s.lstrip("-") if Decimal(s) == 0 else s  # no "-0.00"


def holds(figure: Figure, sources: Sources) -> tuple[bool, str]:
    """Whether the figure is its source at its own precision (within half its last digit, a tie
    either way), and the source so written."""
    value = evaluate(figure.source, sources)
    half = 0.5 * 10.0 ** _exponent(figure.text)
    return abs(value - float(figure.text)) <= half * (1 + 1e-9), as_written(value, figure.text)


def stale(documents: Iterable[Path] | None = None, sources: Sources | None = None) -> list[tuple[Figure, str]]:
    """The bound figures that are not their source, each with the source as it would be written."""
    sources = sources if sources is not None else Sources()
    out = []
    for f in figures(documents):
        ok, want = holds(f, sources)
        if not ok:
            out.append((f, want))
    return out


def write(documents: Iterable[Path] | None = None, sources: Sources | None = None) -> int:
    """Rewrite every stale figure from its source; returns how many were rewritten."""
    sources = sources if sources is not None else Sources()
    n = 0
    for doc in DOCUMENTS if documents is None else documents:
        text = doc.read_text(encoding="utf-8")
        parts, last = [], 0
        for m in _bound(text):
            ok, want = holds(Figure(doc, 0, m.group(1), m.group(2)), sources)
            if not ok:  # the number replaced, its comment and everything else as they are
                parts += [text[last : m.start()], want]
                last = m.start() + len(m.group(1))
        if parts:
            n += len(parts) // 2
            doc.write_text("".join(parts) + text[last:], encoding="utf-8")
    return n


#: A figure with a unit, as the prose writes measured ones (a candidate for binding).
WITH_UNIT = re.compile(
    r"(?<![\w.])-?\d+(?:\.\d+)?(?:e[-+]?\d+)?(?![\d.])(?!<!--=)\s?(?:%|mm|ms|us|V/s|rad/s|1/s|Hz|kg|s\b|x\b|times\b)"
)
#: Generated blocks (``<!-- TAG:NAME -->`` ... ``<!-- /TAG:NAME -->``), whose figures their generator writes.
BLOCK = re.compile(r"<!-- (\w+):([\w-]+) -->.*?<!-- /\1:\2 -->", flags=re.S)


def unbound(documents: Iterable[Path] | None = None) -> list[tuple[Path, int, str]]:
    """Figures with a unit that name no source, outside code, tables and generated blocks: ``(document, line, figure)``.

    Not every one is a measurement (a payload of 250 kg, a 10 ms period, a test's tolerance are the code's own
    constants); the list is where to look for one that is.
    """
    out = []
    for doc in DOCUMENTS if documents is None else documents:
        text = doc.read_text(encoding="utf-8")
        blank = lambda m: "".join(c if c == "\n" else " " for c in m.group(0))  # noqa: E731
        masked = COMMENT.sub(blank, BLOCK.sub(blank, CODE.sub(blank, text)))
        for lineno, line in enumerate(masked.split("\n"), 1):
            if line.lstrip().startswith("|"):
                continue  # a table: generated, or a definition's
            out += [(doc, lineno, m.group(0)) for m in WITH_UNIT.finditer(line)]
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n", 1)[0])
    what = ap.add_mutually_exclusive_group()
    what.add_argument("--write", action="store_true", help="rewrite every stale figure from its source")
    what.add_argument("--unbound", action="store_true", help="list the figures with a unit that name no source")
    args = ap.parse_args(argv)
    if args.unbound:
        found = unbound()
        for doc, line, fig in found:
            print(f"{doc.relative_to(ROOT)}:{line}: {fig}")
        print(f"{len(found)} figures with a unit name no source")
        return 0
    try:
        if args.write:
            print(f"{write()} figures rewritten")
            return 0
        bad = stale()
    except ProseError as exc:
        print(f"prose.py: error: {exc}", file=sys.stderr)
        return 2
    for f, want in bad:
        print(f"{f}: the source gives {want}")
    print(f"{len(figures())} bound figures, {len(bad)} not their source")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
