"""What every benchmark shares: the machine's name and one markdown style for the tables and verdicts."""

from __future__ import annotations

import math
import platform
from collections.abc import Sequence
from pathlib import Path


def _cpu_name() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def _num(x: float) -> str:
    """Three significant digits, without an exponent in the usual range."""
    if x == 0 or not math.isfinite(x):
        return f"{x:g}"
    if 100 <= abs(x) < 1e6:
        return f"{x:.0f}"
    if 1e-3 <= abs(x) < 100:
        return f"{x:.3g}"
    return f"{x:.2e}"


def _table(header: Sequence[str], rows: Sequence[Sequence[str]]) -> list[str]:
    return ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|",
            *("| " + " | ".join(r) + " |" for r in rows)]


def _verdict(ok: bool) -> str:
    return "**PASS**" if ok else "**FAIL**"
