"""Helpers shared by test modules (``tests/`` is on ``sys.path``: pytest puts the root conftest's folder there)."""

from __future__ import annotations

import numpy as np
import pytest

try:
    import mujoco
except ImportError:  # pragma: no cover - MuJoCo is a test extra
    mujoco = None
needs_mujoco = pytest.mark.skipif(mujoco is None, reason="mujoco is not installed")


def rel_err(a, b) -> float:
    """max |a - b| over max |b| (the largest entry sets the scale)."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    return float(np.max(np.abs(a - b)) / max(np.max(np.abs(b)), 1e-300))
