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


def _parent(path: str) -> str:
    head = path.rsplit(".", 1)[0] if "." in path else ""
    return re.sub(r"\[\]$", "", head)


def merge(fields: Iterable[Field]) -> list[Row]:
    """One row per (key path, form, unit, default), in the order the reader first asked for them, each key
    right after the block that holds it (so keys only one example reaches still sit with their siblings)."""
    rows: dict[tuple[str, str, str, str], list[str]] = {}
    for f in fields:
        if f.form == ASKED:
            continue
        docs = rows.setdefault((f.path, f.form, f.unit, f.default), [])
        if f.doc and f.doc not in docs:
            docs.append(f.doc)
    first: dict[str, int] = {}
    for i, (path, *_) in enumerate(rows):
        first.setdefault(path, i)

    def order(item) -> tuple:
        path = item[0][0]
        chain = [path]
        while (path := _parent(path)):
            chain.append(path)
        return tuple(first.get(p, first[chain[0]]) for p in reversed(chain)) + (item[1],)

    ranked = sorted(((key, i) for i, key in enumerate(rows)), key=order)
    return [Row(k[0], k[1], k[2], k[3], " ".join(rows[k])) for k, _ in ranked]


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
