"""Contact schedules of the named gait patterns on the CR6000 (crabster_plan.gait.schedule): the feet down at
each instant counted on a fine grid, against what each pattern is by definition (textbook hexapod gaits:
alternating tripods, a back-to-front wave per side, one leg in swing at a time), and exact fractions for the
grid checks."""

from __future__ import annotations

from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest

from crabster_plan.gait.schedule import (
    PATTERNS,
    LegPhase,
    check_grid,
    grid_step,
    least_support,
    pattern_phases,
    stance_table,
    touchdown_index,
)
from crabster_plan.model.robot_file import load_robot

ROOT = Path(__file__).resolve().parents[2]
CR6000 = load_robot(ROOT / "problems" / "robots" / "cr6000.yaml")
NAMES = [leg.name for leg in CR6000.legs]
BASES = [leg.base_xyz[:2] for leg in CR6000.legs]
# a fine grid of the cycle that misses every switch instant (they sit on multiples of 1/6)
FINE = (np.arange(6000) + 0.5) / 6000


def phases_of(pattern: str) -> dict[str, LegPhase]:
    return dict(zip(NAMES, pattern_phases(pattern, BASES), strict=True))


def down(pattern: str, s) -> np.ndarray:
    return stance_table(list(phases_of(pattern).values()), np.asarray(s, float))


def test_tripod_has_exactly_three_feet_down_except_at_the_handovers():
    counts = down("tripod", FINE).sum(axis=0)
    assert set(counts) == {3}
    handovers = down("tripod", [0.0, 0.5, 1.0]).sum(axis=0)
    assert list(handovers) == [6, 6, 6]  # both tripods carry at the instant of the handover
    # the two tripods: front and rear of one side with the middle of the other
    ph = phases_of("tripod")
    first = {n for n in NAMES if ph[n].phase == ph["forward_left"].phase}
    assert first == {"forward_left", "middle_right", "rear_left"}
    assert all(p.duty == 0.5 for p in ph.values())


def test_wave_has_five_of_six_feet_down_and_swings_rear_to_front_left_then_right():
    counts = down("wave", FINE).sum(axis=0)
    assert set(counts) == {5}
    ph = phases_of("wave")
    swing_start = {n: (p.phase + p.duty) % 1.0 for n, p in ph.items()}
    order = sorted(NAMES, key=lambda n: swing_start[n])
    lifts_after_first = order[order.index("rear_left"):] + order[:order.index("rear_left")]
    assert lifts_after_first == ["rear_left", "middle_left", "forward_left", "rear_right", "middle_right",
                                 "forward_right"]


def test_ripple_sides_in_anti_phase_and_four_feet_down():
    ph = phases_of("ripple")
    for place in ("forward", "middle", "rear"):
        left, right = ph[f"{place}_left"], ph[f"{place}_right"]
        assert (right.phase - left.phase) % 1.0 == pytest.approx(0.5)
        # the left leg is in stance exactly when the right one is half a cycle later
        assert np.array_equal(left.in_stance(FINE), right.in_stance((FINE + 0.5) % 1.0))
    assert set(down("ripple", FINE).sum(axis=0)) == {4}  # 6 legs x 2/3 duty


@pytest.mark.parametrize("pattern", PATTERNS)
def test_each_leg_is_in_stance_its_duty_of_the_cycle(pattern):
    ph = phases_of(pattern)
    expected = {"tripod": 1 / 2, "ripple": 2 / 3, "wave": 5 / 6}[pattern]
    table = down(pattern, FINE)
    for k, name in enumerate(NAMES):
        assert ph[name].duty == pytest.approx(expected)
        assert table[k].mean() == pytest.approx(expected, abs=1e-3), name
        # one stance, one swing per cycle: two switches on the (cyclic) grid
        assert np.count_nonzero(table[k] != np.roll(table[k], 1)) == 2


@pytest.mark.parametrize(("pattern", "step"), [("tripod", 2), ("ripple", 6), ("wave", 6)])
def test_check_grid_finds_the_off_grid_legs_by_exact_fractions(pattern, step):
    phases = list(phases_of(pattern).values())
    assert grid_step(phases, 1000) == step
    for n in (12, 40, 42, 45):
        expected = []
        for i, p in enumerate(phases):
            td = Fraction(p.phase).limit_denominator(100)
            lo = (td + Fraction(p.duty).limit_denominator(100)) % 1
            expected += [(i, which) for which, s in (("touchdown", td), ("lift-off", lo)) if (s * n).denominator != 1]
        assert check_grid(phases, n) == expected
        assert (not expected) == (n % step == 0)


def test_touchdown_index_on_the_collocation_grid():
    n = 12
    s = np.linspace(0.0, 1.0, n + 1)
    assert touchdown_index(LegPhase(0.5, 0.5), s) == 6
    assert touchdown_index(LegPhase(0.5, 0.25), s) == 3
    assert touchdown_index(LegPhase(0.5, 0.0), s) == n  # a touchdown at the start is the next cycle's at s = 1


def test_least_support_equals_the_fine_grid_minimum():
    rng = np.random.default_rng(7)
    for _ in range(50):
        # switches on eighths: the fine grid (offset from them) sees every piece between switches
        phases = [LegPhase(rng.integers(1, 8) / 8, rng.integers(0, 8) / 8) for _ in range(rng.integers(3, 7))]
        fewest, at = least_support(phases)
        grid = stance_table(phases, FINE).sum(axis=0)
        assert fewest == grid.min()
        assert stance_table(phases, np.array([at])).sum() == fewest
