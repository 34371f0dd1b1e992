"""The stroke benchmark's report on stand-in figures (no solve): the gain line of a prescribed-speed stroke."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np

from crabster_plan.bench.stroke import _render


def _gain_line(base_thrust: float) -> str:
    p = SimpleNamespace(name="stand_in", direction=(1.0, 0.0, 0.0), motion="prescribed")
    ev = SimpleNamespace(mean_force=np.array([74.0, 0.0, 0.0]), mean_thrust=74.0, mean_power=150.0)
    base = SimpleNamespace(mean_force=np.array([base_thrust, 0.0, 0.0]), mean_thrust=base_thrust, mean_power=855.0)
    text = _render([], [(p, ev, base)], 3, 1.0, 1.0)
    return next(line for line in text.splitlines() if line.startswith("- `stand_in`"))


def test_the_gain_is_a_ratio_of_thrusts_per_watt_when_the_baseline_pushes_forward():
    # (74 / 150) / (10 / 855) = 42.18
    assert _gain_line(10.0).endswith("42.2x the thrust per watt")


def test_a_baseline_that_pushes_backwards_has_no_ratio():
    line = _gain_line(-1.245)
    assert line.endswith("the baseline gives no forward thrust") and "x the thrust" not in line
