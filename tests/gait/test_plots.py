"""The gait's figures (crabster_plan.gait.plots) drawn from the synthetic CR6000 tripod (synthetic_gait.py): every
file written as a PNG of the figure's size, the numbers the figures write, and figures that only draw."""

from __future__ import annotations

import dataclasses
import subprocess
import sys

import numpy as np
import pytest
from PIL import Image
from synthetic_gait import ROOT, synthetic_gait

from crabster_plan.gait import plots
from crabster_plan.gait.frames import posture_frames
from crabster_plan.gait.schedule import leg_places, pattern_phases
from crabster_plan.io.figures import DPI, plt, save_figure

PNG = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def gait():
    robot, models, ev = synthetic_gait()
    return robot, models, ev, posture_frames(robot, models, ev)


@pytest.fixture(scope="module")
def baseline(gait):
    """A second evaluation to compare with: the same gait drawing 20 % more power (only what the figures read)."""
    ev = gait[2]
    return dataclasses.replace(ev, electrical_power=1.2 * ev.electrical_power, tipover_margin=ev.tipover_margin - 0.1)


def test_every_figure_is_a_png_of_its_size(gait, baseline, tmp_path, monkeypatch):
    """Each file a PNG of the size its figure was made with (fixed margins: saved as made, never cropped)."""
    robot, models, ev, fr = gait
    made = {}

    def save(fig, path):  # the real atomic save, after noting the figure's size in pixels
        w, h = fig.get_size_inches() * DPI
        made[path.stem] = (int(w + 1e-6), int(h + 1e-6))  # Agg truncates the canvas to whole pixels
        return save_figure(fig, path)

    monkeypatch.setattr(plots, "save_figure", save)
    names = {m.leg.name: m.leg.joint_names for m in models}
    paths = plots.gait_figures(tmp_path, ev, baseline, title="cr6000 tripod", postures=fr, joint_names=names)
    assert [p.name for p in paths] == [f"{nm}.png" for nm in plots.GAIT_FIGURES]
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(p.name for p in paths)  # no temporary left
    for p in paths:
        assert p.read_bytes()[:8] == PNG and p.stat().st_size > 20_000
        with Image.open(p) as im:
            assert im.size == made[p.stem]
    assert made["torques"][0] > 1000 and made["postures"][0] > 1500  # six legs, eight instants: wide figures


def test_postures_need_the_sticks_and_unknown_names_fail(gait, tmp_path):
    ev = gait[2]
    paths = plots.gait_figures(tmp_path, ev, only=("gait_diagram", "postures"))
    assert [p.name for p in paths] == ["gait_diagram.png"]
    with pytest.raises(ValueError, match="unknown gait figure"):
        plots.gait_figures(tmp_path, ev, only=("gait_diagram", "gate"))


def test_titles_carry_the_cost_of_transport_and_peaks(gait, baseline):
    ev = gait[2]
    fig = plots.torques_figure(ev, baseline, title="cr6000 tripod")
    text = fig._suptitle.get_text()
    assert text.startswith("cr6000 tripod: ")
    assert f"{ev.cost_of_transport:.4g} J/m" in text and f"baseline {baseline.cost_of_transport:.4g} J/m" in text
    assert baseline.cost_of_transport == pytest.approx(1.2 * ev.cost_of_transport)
    peak = max(float(r.max()) for r in ev.torque_ratio.values())
    assert f"peak torque ratio {peak:.2f}" in text
    titles = [ax.get_title(loc="left") for ax in fig.axes]
    r = ev.torque_ratio["middle_left"]
    assert any(t.startswith("middle_left: peak") and f"joint 2 {r[1].max():.2f}" in t for t in titles)
    plt.close(fig)


def test_legs_read_left_rear_to_front_then_right(gait):
    """The figures' leg order (from the feet's places relative to the body) is the schedule's order of the hips."""
    robot, _, ev, _ = gait
    left, right = leg_places([tuple(leg.base_xyz[:2]) for leg in robot.legs])
    hips = [robot.legs[i].name for i in left + right]
    assert [ev.legs[i] for i in plots.leg_order(ev)] == hips
    assert hips[:3] == ["rear_left", "middle_left", "forward_left"]


def test_duty_factors_are_the_schedules(gait):
    """Stance phases read off the stance rows give the tripod's duty factor and touchdowns."""
    robot, _, ev, _ = gait
    phases = pattern_phases("tripod", [tuple(leg.base_xyz[:2]) for leg in robot.legs])
    np.testing.assert_allclose(plots.duty_factors(ev), [p.duty for p in phases], atol=1e-12)
    for i, p in enumerate(phases):
        starts = [a for a, _ in plots.stance_intervals(ev, i)]
        assert any(abs(a / ev.period - p.phase) < 1e-12 for a in starts) or p.phase == 0.0


def test_plots_compute_no_physics():
    """Importing the figures loads neither the model nor CasADi (figures take results and only draw)."""
    code = ("import sys, crabster_plan.gait.plots; "
            "print(sorted(m for m in sys.modules if m.startswith(('crabster_plan.model', 'casadi'))))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, cwd=ROOT,
                         env={"PYTHONPATH": str(ROOT), "MPLBACKEND": "Agg", "PATH": ""})
    assert out.stdout.strip() == "[]"


def test_a_touchdown_spike_in_friction_usage_keeps_the_axis_readable(gait):
    """A foot loaded with almost nothing at touchdown may show a huge usage: the axis stops at USAGE_AXIS and
    the foot's legend entry still gives the peak."""
    ev = gait[2]
    usage = ev.friction_usage.copy()
    i = int(np.flatnonzero(ev.stance[:, 0])[0])
    usage[i, 0] = 50.0
    fig = plots.foot_forces_figure(dataclasses.replace(ev, friction_usage=usage))
    ax = fig.axes[1]
    assert ax.get_ylim()[1] == pytest.approx(plots.USAGE_AXIS)
    labels = ax.get_legend_handles_labels()[1]
    assert f"{ev.legs[i]} (peak 50.00)" in labels
    assert "off the axis" in ax.get_title(loc="left")
    plt.close(fig)
