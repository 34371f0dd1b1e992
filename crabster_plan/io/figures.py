"""Figure helpers: matplotlib with the non-interactive Agg backend, and PNGs written atomically.

Importing this module imports matplotlib, an optional heavy dependency: only the figure modules of the tasks
import it, and their ``run`` functions import those lazily, so the core package imports without matplotlib.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402

from crabster_plan.io.atomic import write_atomic  # noqa: E402

DPI = 130

__all__ = ["DPI", "plt", "save_png"]


def save_png(fig, path: str | Path) -> Path:
    """Write ``fig`` as a PNG at ``DPI`` to ``path`` atomically and close it."""
    try:
        return write_atomic(Path(path), lambda p: fig.savefig(p, format="png", dpi=DPI))
    finally:
        plt.close(fig)
