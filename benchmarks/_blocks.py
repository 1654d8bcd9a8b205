"""Generated blocks of the documents: text between ``<!-- TAG:NAME -->`` and ``<!-- /TAG:NAME -->`` markers."""

from __future__ import annotations

import re
from collections.abc import Iterable, Mapping
from pathlib import Path


def blocks(text: str, tag: str) -> dict[str, str]:
    """Block name -> what ``text`` holds between its ``tag`` markers."""
    pattern = rf"<!-- {tag}:(\w+) -->\n(.*?)<!-- /{tag}:\1 -->"
    return {m.group(1): m.group(2).strip("\n") for m in re.finditer(pattern, text, flags=re.S)}


def write_blocks(documents: Iterable[Path], tag: str, rendered: Mapping[str, str]) -> None:
    """Rewrite every block of ``rendered`` in the documents that hold it; a block none holds is an error."""
    held: set[str] = set()
    for doc in documents:
        text = doc.read_text(encoding="utf-8")
        for name, body in rendered.items():
            pattern = re.compile(rf"(<!-- {tag}:{name} -->\n).*?(<!-- /{tag}:{name} -->)", flags=re.S)
            if pattern.search(text):
                held.add(name)
                text = pattern.sub(lambda m, b=body: m.group(1) + b + "\n" + m.group(2), text)
        doc.write_text(text, encoding="utf-8")
    missing = sorted(set(rendered) - held)
    if missing:
        raise SystemExit(f"no document has a <!-- {tag}:NAME --> block for {missing}")
