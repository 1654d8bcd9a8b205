"""The test suite's own figures, read from a log of ``.ci/run``: how many tests, and how long each tier took.

Usage: python benchmarks/suite_log.py LOG

``.ci/run`` ends with pytest's summary line (``N passed ... in S s``), the two tier lines that
``tests/conftest.py`` writes (each tier's tests and their time summed over the workers) and its
own wall time (``.ci/run: S s``). This reads them back, refuses a log whose suite did not pass
or that lacks one of them, and returns the figures; ``python benchmarks/records.py --suite-log
LOG`` keeps them as the ``suite`` record, from which the README's and ``docs/testing.md``'s
sentences on the suite's time are rendered (nothing there is typed).
"""

from __future__ import annotations

import argparse
import re
import sys
from pathlib import Path

#: pytest's last line: ``===== 955 passed, 3 warnings in 530.12s (0:08:50) =====``.
SUMMARY = re.compile(r"^=+ (?P<counts>.*?) in (?P<seconds>[\d.]+)s(?: \([\d:]+\))? =+$", re.M)
TIER = re.compile(
    r"^(?P<tier>quick tier|the rest of the suite)\b.*?: (?P<tests>\d+) tests, (?P<seconds>[\d.]+) s", re.M
)
WHOLE = re.compile(r"^\.ci/run: (?P<seconds>\d+) s$", re.M)
WORKERS = re.compile(r"^created: (?P<workers>\d+)/\d+ workers", re.M)


class LogError(ValueError):
    """A log that does not hold a passing suite's figures (what is missing, in the message)."""


def read_log(text: str) -> dict[str, float]:
    """The suite's figures in the text of a ``.ci/run`` log.

    Returns ``tests`` (passed), ``suite_s`` (pytest's wall time), ``workers``, ``quick_tests``,
    ``quick_test_s`` and ``rest_tests``, ``rest_test_s`` (each tier's test time summed over the
    workers [s]) and ``ci_run_s`` (the whole of ``.ci/run`` [s]).

    Raises:
        LogError: No summary line, a suite with failures or errors, or a figure missing.
    """
    summaries = list(SUMMARY.finditer(text))
    if not summaries:
        raise LogError("no pytest summary line (`== N passed in S s ==`): not a finished run's log")
    last = summaries[-1]
    counts = dict((word, int(n)) for n, word in re.findall(r"(\d+) (\w+)", last["counts"]))
    bad = {k: v for k, v in counts.items() if k in ("failed", "error", "errors") and v}
    if bad or "passed" not in counts:
        raise LogError(f"the suite did not pass: {last['counts']}")
    tiers = {m["tier"]: m for m in TIER.finditer(text)}
    whole, workers = WHOLE.search(text), WORKERS.search(text)
    missing = [name for name, found in (("the quick tier's line", tiers.get("quick tier")),
                                        ("the rest's tier line", tiers.get("the rest of the suite")),
                                        ("`.ci/run: S s`", whole)) if found is None]  # fmt: skip
    if missing:
        raise LogError(f"the log lacks {', '.join(missing)}")
    quick, rest = tiers["quick tier"], tiers["the rest of the suite"]
    return {
        "tests": float(counts["passed"]),
        "suite_s": float(last["seconds"]),
        "workers": float(workers["workers"]) if workers else 1.0,
        "quick_tests": float(quick["tests"]),
        "quick_test_s": float(quick["seconds"]),
        "rest_tests": float(rest["tests"]),
        "rest_test_s": float(rest["seconds"]),
        "ci_run_s": float(whole["seconds"]),
    }


def main(argv: list[str] | None = None) -> dict[str, float]:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("log", type=Path, help="a log of .ci/run (its standard output and error)")
    args = ap.parse_args(argv)
    try:
        figures = read_log(args.log.read_text(encoding="utf-8", errors="replace"))
    except (OSError, LogError) as exc:
        raise SystemExit(f"{args.log}: {exc}") from None
    for k, v in figures.items():
        print(f"{k}: {v:g}")
    return figures


if __name__ == "__main__":
    main(sys.argv[1:])
