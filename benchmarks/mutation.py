"""Mutation testing of the controllers: plant small bugs, one at a time, and see which tests catch them.

Usage: python benchmarks/mutation.py [--files control/smc.py ...] [--sample N] [--seed S]
                                     [--tests "tests/test_gains.py tests/test_estimators.py"] [--anchors]

Each mutant changes one operator or constant of the source (``+`` <-> ``-``, ``*`` <-> ``/``,
comparisons turned over, a unary minus dropped, a number doubled or zero made one), in place in
this checkout (an editable install runs it), and runs the given tests (and, with ``--anchors``,
``python tests/anchors.py --check paper/linear``, the figures of record); the mutant is killed if
any fails. The source is restored after every mutant, whatever happens. Prints the kill rate per
file and lists the survivors (file, line, the change), which ``docs/testing.md`` discusses.

A full run over ``control/`` takes hours on two cores; ``--sample`` draws that many mutants per
file (seeded) for a figure in minutes.
"""

from __future__ import annotations

import argparse
import ast
import random
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


@dataclass(frozen=True)
class Mutant:
    file: str
    line: int
    col: int
    what: str
    source: str


_SWAP = {ast.Add: ast.Sub, ast.Sub: ast.Add, ast.Mult: ast.Div, ast.Div: ast.Mult}
_CMP = {ast.Lt: ast.GtE, ast.LtE: ast.Gt, ast.Gt: ast.LtE, ast.GtE: ast.Lt}


def _docstring_lines(tree: ast.AST) -> set[int]:
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, (ast.Module, ast.FunctionDef, ast.ClassDef, ast.AsyncFunctionDef)) and node.body:
            first = node.body[0]
            if isinstance(first, ast.Expr) and isinstance(getattr(first, "value", None), ast.Constant):
                out.update(range(first.lineno, (first.end_lineno or first.lineno) + 1))
    return out


def mutants(path: Path) -> list[Mutant]:
    """Every single-point mutant of a file (operators, comparisons, unary minus, numbers)."""
    text = path.read_text(encoding="utf-8")
    tree = ast.parse(text)
    skip = _docstring_lines(tree)
    points = []
    for node in ast.walk(tree):
        if getattr(node, "lineno", None) in skip:
            continue
        if isinstance(node, ast.BinOp) and type(node.op) in _SWAP:
            points.append((node, "op"))
        elif isinstance(node, ast.Compare) and len(node.ops) == 1 and type(node.ops[0]) in _CMP:
            points.append((node, "cmp"))
        elif isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.USub):
            points.append((node, "neg"))
        elif isinstance(node, ast.Constant) and type(node.value) in (int, float) and not isinstance(node.value, bool):
            points.append((node, "num"))
    out = []
    rel = path.relative_to(ROOT).as_posix()
    for k, (node, kind) in enumerate(points):
        tree_k = ast.parse(text)
        target = [
            n
            for n in ast.walk(tree_k)
            if getattr(n, "lineno", None) in {node.lineno}
            and getattr(n, "col_offset", None) == node.col_offset
            and type(n) is type(node)
        ]
        if not target:
            continue
        n = target[0]
        if kind == "op":
            what = f"{type(n.op).__name__} -> {_SWAP[type(n.op)].__name__}"
            n.op = _SWAP[type(n.op)]()
        elif kind == "cmp":
            what = f"{type(n.ops[0]).__name__} -> {_CMP[type(n.ops[0])].__name__}"
            n.ops = [_CMP[type(n.ops[0])]()]
        elif kind == "neg":
            what = "unary minus dropped"
            parent = [p for p in ast.walk(tree_k) for c in ast.iter_child_nodes(p) if c is n]
            if not parent:
                continue
            for field, value in ast.iter_fields(parent[0]):
                if value is n:
                    setattr(parent[0], field, n.operand)
                elif isinstance(value, list):
                    setattr(parent[0], field, [n.operand if v is n else v for v in value])
        else:
            new = 1 if n.value == 0 else n.value * 2
            what = f"{n.value!r} -> {new!r}"
            n.value = type(n.value)(new)
        try:
            src = ast.unparse(tree_k)
        except Exception:  # pragma: no cover - an unparsable mutant is skipped
            continue
        out.append(Mutant(rel, node.lineno, node.col_offset, what, src))
    return out


def _killed(tests: list[str], anchors: bool, timeout: float) -> bool:
    cmd = [sys.executable, "-m", "pytest", "-x", "-q", "-p", "no:cacheprovider", *tests]
    try:
        if subprocess.run(cmd, cwd=ROOT, capture_output=True, timeout=timeout).returncode != 0:
            return True
        if anchors:
            check = [sys.executable, "tests/anchors.py", "--check", "paper/linear"]
            return subprocess.run(check, cwd=ROOT, capture_output=True, timeout=timeout).returncode != 0
    except subprocess.TimeoutExpired:
        return True  # a mutant that hangs the loop is caught by the suite's own time limits
    return False


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--files", nargs="+", default=["control/smc.py", "control/fuzzy.py", "control/observer.py"])
    ap.add_argument("--tests", default="tests/test_gains.py tests/test_estimators.py")
    ap.add_argument("--anchors", action="store_true", help="also rerun the figures of record of the paper case")
    ap.add_argument("--sample", type=int, default=0, help="mutants per file, drawn at random (0: all)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--timeout", type=float, default=300.0)
    args = ap.parse_args(argv)
    rng = random.Random(args.seed)
    tests = args.tests.split()
    total_k = total_n = 0
    survivors: list[Mutant] = []
    t0 = time.perf_counter()
    for f in args.files:
        path = ROOT / f
        original = path.read_text(encoding="utf-8")
        ms = mutants(path)
        if args.sample and len(ms) > args.sample:
            ms = rng.sample(ms, args.sample)
        killed = 0
        try:
            for m in ms:
                path.write_text(m.source, encoding="utf-8")
                if _killed(tests, args.anchors, args.timeout):
                    killed += 1
                else:
                    survivors.append(m)
                path.write_text(original, encoding="utf-8")
        finally:
            path.write_text(original, encoding="utf-8")
        total_k += killed
        total_n += len(ms)
        print(f"{f}: {killed}/{len(ms)} killed ({killed / max(len(ms), 1):.0%})", flush=True)
    print(f"all: {total_k}/{total_n} killed ({total_k / max(total_n, 1):.0%}) in {time.perf_counter() - t0:.0f} s")
    for m in survivors:
        print(f"  survived {m.file}:{m.line}: {m.what}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
