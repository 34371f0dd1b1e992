"""The problem-file reference: the :class:`~crabster_plan.io.schema.Field` records a kind's own reader leaves
while :func:`~crabster_plan.io.schema.recording`, merged into one row per key and form, and rendered as a text
table (``crabster-plan schema KIND``) or as Markdown (``docs/problem-files.md``). Nothing here knows a key: the
keys, forms, bounds and defaults are what the readers validate, the meanings the ``doc=`` texts at their calls."""

from __future__ import annotations

import re
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

from crabster_plan.io.schema import ASKED, Field


@dataclass(frozen=True)
class Row:
    """One line of the reference: a key ``path`` with one ``form``, ``default`` and ``unit`` and its ``doc``
    (empty when no call documented it: the generator's test rejects that)."""

    path: str
    form: str
    unit: str
    default: str
    doc: str


def merge(fields: Iterable[Field]) -> list[Row]:
    """One row per (key path, form, unit, default), in the order the readers ask for them: a row first seen
    in a later example is placed right after the row its reader asked for just before it (so ``leg``, given
    only by one example, sits after ``robot`` where the reader reads it, not at the end)."""
    order: list[tuple[str, str, str, str]] = []
    docs: dict[tuple[str, str, str, str], list[str]] = {}
    prev = None
    for f in fields:
        if f.form == ASKED:
            continue
        key = (f.path, f.form, f.unit, f.default)
        if key not in docs:
            docs[key] = []
            at = len(order)
            if prev is not None:
                at = order.index(prev) + 1
                if _within(f.path, prev[0]):  # a new key of the block just opened: after the block's known keys
                    while at < len(order) and _within(order[at][0], prev[0]):
                        at += 1
            order.insert(at, key)
        if f.doc and f.doc not in docs[key]:
            docs[key].append(f.doc)
        prev = key
    # each key then right after the block that holds it (a reader that reads another file in the middle of a
    # block, a robot's included leg, interleaves that file's keys)
    first: dict[str, int] = {}
    for i, key in enumerate(order):
        first.setdefault(key[0], i)

    def chain(item: tuple[int, tuple[str, str, str, str]]) -> tuple[int, ...]:
        i, (path, *_) = item
        paths = [path]
        while (path := _parent(path)):
            paths.append(path)
        return (*(first.get(p, first[paths[0]]) for p in reversed(paths)), i)

    return [Row(*key, " ".join(docs[key])) for _, key in sorted(enumerate(order), key=chain)]


def _within(path: str, block: str) -> bool:
    """Whether ``path`` is a key inside the block ``block`` (``a.b[].c`` is inside ``a.b``)."""
    return path.startswith((f"{block}.", f"{block}[]."))


def _parent(path: str) -> str:
    """``a.b[].c`` -> ``a.b``; ``a`` -> ``""``."""
    head = path.rsplit(".", 1)[0] if "." in path else ""
    return re.sub(r"\[\]$", "", head)


def render_text(rows: Sequence[Row]) -> str:
    """An aligned table: key, type, unit, default, meaning."""
    head = ("key", "type", "unit", "default", "meaning")
    table = [head] + [(r.path, r.form, r.unit, r.default, r.doc) for r in rows]
    widths = [max(len(t[c]) for t in table) for c in range(4)]
    return "\n".join("  ".join(t[c].ljust(widths[c]) for c in range(4)) + "  " + t[4] for t in table).rstrip() + "\n"


def _cell(text: str) -> str:
    return text.replace("|", "\\|")


def render_markdown(rows: Sequence[Row]) -> str:
    """A Markdown table: key, type, unit, default, meaning."""
    lines = ["| key | type | unit | default | meaning |", "|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| `{_cell(r.path)}` | {_cell(r.form)} | {_cell(r.unit)} | {_cell(r.default)} | "
                     f"{_cell(r.doc)} |")
    return "\n".join(lines) + "\n"
