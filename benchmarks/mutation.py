"""Mutation testing of the controllers and the reductions: plant small bugs, one at a time, and see which tests catch them.

Usage: python benchmarks/mutation.py [--files control/smc.py stewart_pin/model/velocity_map.py:216-395 ...]
                                     [--tests "tests/test_control_parts.py ..."] [--anchors]
                                     [--sample N] [--seed S] [--workers W] [--json fates.json]
                                     [--survivors-of fates.json] [--record NAME]
       python benchmarks/mutation.py --render

Each mutant changes one operator or constant of the source (``+`` <-> ``-``, ``*`` <-> ``/``,
comparisons turned over, a unary minus dropped, a number doubled or zero made one). The files
are never written: a parent process imports the heavy dependencies once (and, when only
``control/`` is mutated, the model with its compiled kernels), then forks one child per mutant,
``--workers`` at a time; the child serves the mutated module through an import hook (a compiled
module from a file of its own, so numba compiles the mutant instead of loading the original's
cache) and runs the given tests with ``pytest -x``, and with ``--anchors`` the figures of record of
the paper case (``tests/anchors.py``). A failing test, an error or a hang past ``--timeout`` kills
the mutant. Before the mutants, every file is run unchanged through the same path and must
survive (the harness itself is checked). Prints the kill rate per file and the survivors;
``--json`` keeps every fate, and ``--survivors-of`` reruns only an earlier run's survivors (for
example again with ``--anchors``, or after new tests; with ``--record`` the record then holds the
earlier run's whole population, its survivors' fates those of the rerun). ``--record NAME`` keeps the run in ``benchmarks/mutation/NAME.json``
and rewrites the table of ``docs/testing.md`` from every record (a test checks the table is what
the records render); the document discusses each survivor.
"""

from __future__ import annotations

import argparse
import ast
import importlib.abc
import importlib.util
import json
import os
import random
import shlex
import signal
import subprocess
import sys
import tempfile
import time
import tomllib
from collections import Counter
from dataclasses import dataclass
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
DEFAULT_FILES = [str(p.relative_to(ROOT)) for p in sorted((ROOT / "control").glob("*.py"))]
DEFAULT_TESTS = "tests/test_control_parts.py tests/test_gains.py tests/test_estimators.py tests/test_control.py tests/test_errors.py"


@dataclass(frozen=True)
class Mutant:
    file: str
    index: int  # its place among the file's mutants (two mutants may share a line, column and kind)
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
            if type(n) is type(node)
            and (n.lineno, n.col_offset, n.end_lineno, n.end_col_offset)
            == (node.lineno, node.col_offset, node.end_lineno, node.end_col_offset)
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
        out.append(Mutant(rel, len(out), node.lineno, node.col_offset, what, src))
    return out


def module_name(rel: str) -> str:
    """The import name of a source file of this checkout (``control/smc.py`` -> ``stewart_pin.control.smc``;
    a tool of ``benchmarks/`` by its own name, as its tests import it from that folder)."""
    parts = Path(rel).with_suffix("").parts
    if parts[0] in ("control", "analysis"):
        parts = ("stewart_pin", *parts)
    elif parts[0] == "benchmarks":
        parts = parts[1:]
    return ".".join(parts)


class _MutantFinder(importlib.abc.MetaPathFinder, importlib.abc.Loader):
    """Serves one module from the mutant's source instead of its file (in the forked child only)."""

    def __init__(self, name: str, source: str, filename: str):
        self.name, self.source, self.filename = name, source, filename

    def find_spec(self, fullname, path=None, target=None):  # noqa: D102
        if fullname != self.name:
            return None
        spec = importlib.util.spec_from_loader(fullname, self, origin=self.filename)
        spec.has_location = True
        return spec

    def create_module(self, spec):  # noqa: D102
        return None

    def exec_module(self, module):  # noqa: D102
        module.__file__ = self.filename
        exec(compile(self.source, self.filename, "exec"), module.__dict__)


def _child(m: Mutant, tests: list[str], anchors: bool, scratch: Path) -> int:
    """In a forked child: import the mutant in place of its module, run the tests; 0 when it survives."""
    os.chdir(ROOT)
    null = os.open(os.devnull, os.O_WRONLY)
    os.dup2(null, 1)
    os.dup2(null, 2)
    # numba caches compiled code by source file: a compiled module's mutant gets a file of its own, so
    # it is compiled afresh instead of loading the original's cache
    filename = str(ROOT / m.file)
    if "numba" in m.source:
        import numba

        # compiled code reads and writes past an array's end silently: with bounds checking on, a mutant
        # that indexes out of range is an error (the unchanged file passes with it on, checked first)
        numba.config.BOUNDSCHECK = 1
        path = scratch / f"m{os.getpid()}" / Path(m.file).name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(m.source, encoding="utf-8")
        filename = str(path)
    sys.meta_path.insert(0, _MutantFinder(module_name(m.file), m.source, filename))
    import pytest

    rc = pytest.main(["-x", "-q", "-p", "no:cacheprovider", *tests])
    if rc != 0:
        return 1
    if anchors:
        sys.path.insert(0, str(ROOT / "tests"))
        import anchors as figures

        if figures.moved(figures.load(), figures.run_all(workers=1, only="paper/linear")):
            return 1
    return 0


def _preload(files: list[str]) -> None:
    """Import, once in the parent, what every child would otherwise import again (never a mutated module).

    The children are forked from this process, so third-party imports (Pinocchio, numba, scipy, pytest)
    and, when only ``control/`` is mutated, the model with its compiled kernels, cost nothing per mutant.
    """
    import hypothesis  # noqa: F401
    import matplotlib  # noqa: F401
    import numba  # noqa: F401
    import pinocchio  # noqa: F401
    import pytest  # noqa: F401
    import scipy.integrate  # noqa: F401
    import scipy.signal  # noqa: F401

    if all(f.startswith("control/") for f in files):
        import stewart_pin
        from stewart_pin import kernels

        kernels.warm_up(stewart_pin.StewartPlatform.from_urdf())


def run(ms: list[Mutant], tests: list[str], anchors: bool, timeout: float, workers: int) -> dict[Mutant, str]:
    """Every mutant's fate (``killed``, ``survived`` or ``timeout``), ``workers`` forked children at a time."""
    fate: dict[Mutant, str] = {}
    todo = list(ms)
    running: dict[int, tuple[Mutant, float]] = {}
    with tempfile.TemporaryDirectory() as scratch:
        while todo or running:
            while todo and len(running) < workers:
                m = todo.pop(0)
                pid = os.fork()
                if pid == 0:  # pragma: no cover - the child
                    code = 2
                    try:
                        code = _child(m, tests, anchors, Path(scratch))
                    except BaseException:
                        code = 3
                    finally:
                        os._exit(code)
                running[pid] = (m, time.monotonic())
            time.sleep(0.02)
            for pid, (m, started) in list(running.items()):
                done, status = os.waitpid(pid, os.WNOHANG)
                if done:
                    fate[m] = "survived" if os.waitstatus_to_exitcode(status) == 0 else "killed"
                    del running[pid]
                elif time.monotonic() - started > timeout:
                    os.kill(pid, signal.SIGKILL)
                    os.waitpid(pid, 0)
                    fate[m] = "timeout"
                    del running[pid]
    return fate


def select(spec: str) -> tuple[Path, range | None]:
    """``path`` or ``path:first-last`` (mutate only those lines, e.g. the reductions of a file)."""
    path, _, lines = spec.partition(":")
    if not lines:
        return ROOT / path, None
    first, _, last = lines.partition("-")
    return ROOT / path, range(int(first), int(last) + 1)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument(
        "--files", nargs="+", default=DEFAULT_FILES, help="files to mutate, each `path` or `path:first-last`"
    )
    ap.add_argument("--tests", default=DEFAULT_TESTS)
    ap.add_argument("--anchors", action="store_true", help="also rerun the figures of record of the paper case")
    ap.add_argument("--sample", type=int, default=0, help="mutants per file, drawn at random (0: all)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--timeout", type=float, default=300.0, help="[s] per mutant; a mutant that hangs counts as killed")
    ap.add_argument("--workers", type=int, default=len(os.sched_getaffinity(0)))
    ap.add_argument("--json", type=Path, default=None, help="write every mutant's fate to this file")
    ap.add_argument(
        "--record",
        metavar="NAME",
        default=None,
        help="also keep the run as benchmarks/mutation/NAME.json, from which docs/testing.md's table is rendered",
    )
    ap.add_argument("--render", action="store_true", help="only rewrite docs/testing.md's table from the records")
    ap.add_argument(
        "--backfill-code",
        action="store_true",
        help="give the rows of records made before rows kept their code the code of their line, where the"
        " record's files are unchanged since the commit that wrote it; then rewrite the table",
    )
    ap.add_argument(
        "--survivors-of",
        type=Path,
        default=None,
        help="run only the mutants that survived in this earlier --json (e.g. again, with --anchors)",
    )
    args = ap.parse_args(argv)
    if args.render or args.backfill_code:
        for line in backfill_code() if args.backfill_code else []:
            print(line)
        write_table()
        return 0
    rng = random.Random(args.seed)
    tests = args.tests.split()
    chosen: list[Mutant] = []
    for spec in args.files:
        path, lines = select(spec)
        ms = [m for m in mutants(path) if lines is None or m.line in lines]
        if args.sample and len(ms) > args.sample:
            ms = rng.sample(ms, args.sample)
        chosen += ms
    if args.survivors_of is not None:
        alive = {(r["file"], r["index"]) for r in json.loads(args.survivors_of.read_text()) if r["fate"] == "survived"}
        chosen = [m for m in chosen if (m.file, m.index) in alive]
    _preload([m.file for m in chosen])
    t0 = time.perf_counter()
    # the harness itself first: each file served unchanged through the same path must pass the tests
    files = list(dict.fromkeys(m.file for m in chosen))
    same = [Mutant(f, -1, 0, 0, "unchanged", (ROOT / f).read_text(encoding="utf-8")) for f in files]
    broken = [
        m.file for m, v in run(same, tests, args.anchors, args.timeout, max(args.workers, 1)).items() if v != "survived"
    ]
    if broken:
        print(f"the tests fail with these files unchanged, nothing to measure: {broken}", file=sys.stderr)
        return 1
    fate = run(chosen, tests, args.anchors, args.timeout, max(args.workers, 1))
    for f in files:
        mine = [m for m in chosen if m.file == f]
        k = sum(fate[m] != "survived" for m in mine)
        print(f"{f}: {k}/{len(mine)} killed ({k / max(len(mine), 1):.0%})", flush=True)
    k = sum(v != "survived" for v in fate.values())
    print(f"all: {k}/{len(chosen)} killed ({k / max(len(chosen), 1):.0%}) in {time.perf_counter() - t0:.0f} s")
    for m in chosen:
        if fate[m] != "killed":
            print(f"  {fate[m]} {m.file}:{m.line}:{m.col}: {m.what}")
    if args.json is not None:
        rows = [
            {"file": m.file, "index": m.index, "line": m.line, "col": m.col, "what": m.what, "fate": fate[m]}
            for m in chosen
        ]
        args.json.write_text(json.dumps(rows, indent=1) + "\n", encoding="utf-8")
    if args.record is not None:
        RECORDS.mkdir(exist_ok=True)
        record = {
            "command": shlex.join(["python", "benchmarks/mutation.py", *(argv if argv is not None else sys.argv[1:])]),
            "date": time.strftime("%Y-%m-%d"),
            "tests": tests,
            "rows": [
                {"file": m.file, "line": m.line, "what": m.what, "fate": fate[m], "code": _code(m.file, m.line)}
                for m in chosen
            ],
        }
        if args.survivors_of is not None:  # the whole earlier population: its killed as they were, its survivors rerun
            again = {(m.file, m.index): fate[m] for m in chosen}
            earlier = json.loads(args.survivors_of.read_text())
            record["rows"] = [
                {
                    "file": r["file"],
                    "line": r["line"],
                    "what": r["what"],
                    "fate": again.get((r["file"], r["index"]), r["fate"]),
                    "code": _code(r["file"], r["line"]),
                }
                for r in earlier
            ]
            record["rerun_of"] = args.survivors_of.name
        (RECORDS / f"{args.record}.json").write_text(json.dumps(record, indent=1) + "\n", encoding="utf-8")
        write_table()
    return 0


def _code(rel: str, line: int) -> str:
    """The source line ``line`` of ``rel`` as it is now, stripped: what an equivalence is stated against."""
    lines = (ROOT / rel).read_text(encoding="utf-8").splitlines()
    return lines[line - 1].strip() if 0 < line <= len(lines) else ""


def _git(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(["git", *args], cwd=ROOT, capture_output=True, text=True, check=False)


def _bare(rows: list[dict]) -> list[tuple]:
    return [(r["file"], r["line"], r["what"], r["fate"]) for r in rows]


def _content_commit(rel: str, rec: dict) -> str:
    """The oldest commit from which the record at ``rel`` has had its rows' fates as now ('' if none)."""
    found = ""
    for commit in _git("log", "--follow", "--format=%H", "--", rel).stdout.split():
        names = _git("show", "--name-only", "--format=", commit).stdout.split()
        then = [n for n in names if n.startswith("benchmarks/mutation/") and n.endswith(".json")]
        older = None
        for n in then:
            shown = _git("show", f"{commit}:{n}")
            if shown.returncode == 0 and _bare(json.loads(shown.stdout)["rows"]) == _bare(rec["rows"]):
                older = commit
        if older is None:
            break
        found = older
    return found


def backfill_code() -> list[str]:
    """Add each row's ``code`` to the records that lack it, where that is still the code the run mutated.

    A record's line numbers are those of its files when it was run. They are taken to be the lines
    of the files now only where none of the files has changed since the commit that last wrote the
    record's content (nor in the work tree) and every row's line and mutation is one this runner
    generates from the file now (a file edited between the run and that commit shifts its lines,
    and its rows then name mutations their lines do not hold). Returns one line per record:
    backfilled, or why not.
    """
    out = []
    for path in sorted(RECORDS.glob("*.json")):
        rec = json.loads(path.read_text(encoding="utf-8"))
        if all("code" in r for r in rec["rows"]):
            continue
        rel = path.relative_to(ROOT).as_posix()
        commit = _content_commit(rel, rec)
        files = sorted({r["file"] for r in rec["rows"]})
        moved = [f for f in files if not commit or _git("diff", "--quiet", commit, "--", f).returncode != 0]
        if moved:
            out.append(f"{path.stem}: left as it is, changed since it was recorded: {', '.join(moved)}")
            continue
        unmatched = []
        for f in files:
            have = Counter((m.line, m.what) for m in mutants(ROOT / f))
            need = Counter((r["line"], r["what"]) for r in rec["rows"] if r["file"] == f)
            if need - have:
                unmatched.append(f"{f} ({sum((need - have).values())} rows)")
        if unmatched:
            out.append(f"{path.stem}: left as it is, rows whose line holds no such mutation: {', '.join(unmatched)}")
            continue
        for r in rec["rows"]:
            r["code"] = _code(r["file"], r["line"])
        path.write_text(json.dumps(rec, indent=1) + "\n", encoding="utf-8")
        out.append(f"{path.stem}: code backfilled ({len(rec['rows'])} rows, files as of {commit[:7]})")
    return out


# ------------------------------------------------------------------ the table of docs/testing.md
RECORDS = ROOT / "benchmarks" / "mutation"
TESTING = ROOT / "docs" / "testing.md"
#: Survivors shown equivalent: each ``[[mutant]]`` names a file, the mutated line's code, the mutation
#: and why no input can tell the mutant from the original. A record's survivor is equivalent when a
#: row of its file, code and mutation is here (records from before rows kept their code are not judged).
EQUIVALENT = RECORDS / "equivalent.toml"


def equivalents() -> list[dict[str, Any]]:
    """The entries of :data:`EQUIVALENT`, each with ``file``, ``code``, ``what`` and ``why``.

    An entry may also have ``was``: the line's earlier code, rewritten since without changing what
    the mutation does to it (a scratch array made on the stack instead of the heap, say), so that the
    survivors of records made on the earlier code stay explained by the same reason.
    """
    if not EQUIVALENT.exists():
        return []
    entries = tomllib.loads(EQUIVALENT.read_text(encoding="utf-8")).get("mutant", [])
    for e in entries:
        missing = {"file", "code", "what", "why"} - set(e)
        if missing:
            raise SystemExit(f"{EQUIVALENT.name}: an entry without {sorted(missing)}: {e}")
    return entries


def _known(entries: list[dict[str, Any]]) -> set[tuple[str, str, str]]:
    """Every (file, code, mutation) an entry explains: its code now and what the line was (``was``)."""
    return {(e["file"], code, e["what"]) for e in entries for code in [e["code"], *e.get("was", [])]}


def _is_equivalent(row: dict, known: set[tuple[str, str, str]]) -> bool:
    return row["fate"] == "survived" and (row["file"], row.get("code"), row["what"]) in known


def render_table() -> str:
    """Markdown of every recorded run (benchmarks/mutation/*.json): per module its kill rate and survivors.

    ``score`` is the killed share of the mutants not shown equivalent (``equivalent.toml``); ``-``
    where the record predates the rows' code, so that no survivor of it is judged. A survivor
    whose line's code is no longer in its file is marked "rewritten since" (the record is the
    file as it was when it ran).
    """
    known = _known(equivalents())
    current: dict[str, set[str]] = {}

    def now(f: str) -> set[str]:
        if f not in current:
            path = ROOT / f
            text = path.read_text(encoding="utf-8") if path.exists() else ""
            current[f] = {line.strip() for line in text.splitlines()}
        return current[f]

    lines = [
        "| run | module | mutants | killed | rate | equivalent | score | survivors not shown equivalent (line: mutation) |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for path in sorted(RECORDS.glob("*.json")):
        rec = json.loads(path.read_text(encoding="utf-8"))
        files = list(dict.fromkeys(r["file"] for r in rec["rows"]))
        for f in files:
            mine = [r for r in rec["rows"] if r["file"] == f]
            k = sum(r["fate"] != "survived" for r in mine)
            judged = all("code" in r for r in mine)
            eq = sum(_is_equivalent(r, known) for r in mine)
            alive = [r for r in mine if r["fate"] == "survived" and not _is_equivalent(r, known)]
            text = (
                "; ".join(
                    f"{r['line']}: {r['what']}"
                    + ("" if "code" not in r or r["code"] in now(f) else " (rewritten since)")
                    for r in alive
                )
                or "none"
            )
            # no mutant left once the equivalent ones are set aside: there is nothing to score
            score = ("n/a" if len(mine) == eq else f"{k / (len(mine) - eq):.0%}") if judged else "-"
            lines.append(
                f"| `{path.stem}` ({rec['date']}) | `{f}` | {len(mine)} | {k} | {k / max(len(mine), 1):.0%} | "
                f"{eq if judged else '-'} | {score} | {text} |"
            )
    return "\n".join(lines)


def render_equivalents() -> str:
    """Markdown of :data:`EQUIVALENT`: per module, the mutated code, the mutation and why it is equivalent."""
    lines = ["| module | code | mutation | why it is equivalent |", "|---|---|---|---|"]
    for e in sorted(equivalents(), key=lambda e: (e["file"], e["code"], e["what"])):
        code, why = (e[k].replace("|", "\\|") for k in ("code", "why"))  # a pipe would end the cell
        was = "".join(" (was `" + w.replace("|", "\\|") + "`)" for w in e.get("was", []))
        lines.append(f"| `{e['file']}` | `{code}`{was} | {e['what']} | {why} |")
    return "\n".join(lines)


def write_table() -> None:
    """Rewrite docs/testing.md's ``<!-- mutation:table -->`` and ``<!-- mutation:equivalent -->`` blocks."""
    sys.path.insert(0, str(ROOT / "benchmarks"))
    from _blocks import write_blocks

    write_blocks([TESTING], "mutation", {"table": render_table(), "equivalent": render_equivalents()})


if __name__ == "__main__":
    sys.exit(main())
