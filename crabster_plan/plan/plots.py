"""Figures of planned and retimed trajectories and of plan comparisons.

matplotlib is imported with the non-interactive Agg backend, so plots work on machines without a display; the
run functions import this module lazily, so the core package imports without it. Every figure is written as PNG
through :func:`~crabster_plan.io.atomic.write_atomic`.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np  # noqa: E402

from crabster_plan.io.figures import plt, save_figure  # noqa: E402

# ---- planned trajectories ---------------------------------------------------------------------------------
TRAJECTORY_FIGURES = ("joints", "torque_breakdown", "water_power")


def plot_trajectory(out_dir: str | Path, arrays: dict, names: Sequence[str], title: str,
                    knot_t: np.ndarray | None = None, limits: dict | None = None,
                    only: Sequence[str] = TRAJECTORY_FIGURES) -> list[Path]:
    """Joint angles, rates and torques; the torque breakdown per joint; the power the water takes.

    ``arrays`` as :func:`crabster_plan.plan.export.sample_outputs` returns them (SI units); ``limits`` may hold
    ``torque`` and ``velocity`` bound arrays [N m, rad/s] drawn as dashed lines. ``only``: which of
    :data:`TRAJECTORY_FIGURES` to draw (``<name>.png`` each)."""
    out = Path(out_dir)
    limits = limits or {}
    paths = []
    if "joints" in only:
        paths.append(_plot_joints(out, arrays, names, title, knot_t, limits))
    if "torque_breakdown" in only:
        paths.append(_plot_breakdown(out, arrays, names, title))
    if "water_power" in only:
        paths.append(_plot_water_power(out, arrays, title))
    return paths


def _plot_joints(out: Path, arrays: dict, names: Sequence[str], title: str, knot_t, limits: dict) -> Path:
    t = arrays["t"]
    fig, axes = plt.subplots(3, 1, figsize=(8, 8.5), sharex=True)
    for ax, key, label, scale in ((axes[0], "q", "angle [deg]", 180 / np.pi),
                                  (axes[1], "qd", "rate [deg/s]", 180 / np.pi),
                                  (axes[2], "tau", "torque [N m]", 1.0)):
        for i, nm in enumerate(names):
            line, = ax.plot(t, arrays[key][i] * scale, label=nm)
            lim = limits.get({"qd": "velocity", "tau": "torque"}.get(key, ""))
            if lim is not None and np.isfinite(lim[i]):
                for sgn in (1, -1):
                    ax.axhline(sgn * lim[i] * scale, color=line.get_color(), ls=":", lw=0.8)
        if knot_t is not None and key == "q":
            ax.plot(knot_t, np.interp(knot_t, t, arrays[key][0]) * scale, "k.", ms=2, label="collocation points")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=7, ncol=3)
    axes[2].set_xlabel("time [s]")
    fig.suptitle(f"{title}: joint motion (dotted: limits)")
    return save_figure(fig, out / "joints.png")


def _plot_breakdown(out: Path, arrays: dict, names: Sequence[str], title: str) -> Path:
    t = arrays["t"]
    n = len(names)
    fig, axes = plt.subplots(n, 1, figsize=(8, 1.9 * n + 1), sharex=True, squeeze=False)
    for i, nm in enumerate(names):
        ax = axes[i, 0]
        ax.plot(t, arrays["tau"][i], "k", lw=1.6, label="tau")
        for key, lab in (("tau_inertial", "inertial M qdd + C qd"), ("D_drag", "drag D"),
                         ("D_lift", "lift D"), ("tau_gravity_buoyancy", "gravity-buoyancy G")):
            ax.plot(t, arrays[key][i], lw=1, label=lab)
        ax.set_ylabel(f"{nm}\n[N m]", fontsize=8)
        ax.grid(alpha=0.3)
    axes[0, 0].legend(fontsize=7, ncol=5, loc="upper center", bbox_to_anchor=(0.5, 1.5))
    axes[-1, 0].set_xlabel("time [s]")
    fig.suptitle(f"{title}: torque breakdown", y=0.995)
    return save_figure(fig, out / "torque_breakdown.png")


def _plot_water_power(out: Path, arrays: dict, title: str) -> Path:
    t = arrays["t"]
    fig, ax = plt.subplots(figsize=(8, 3.2))
    ax.plot(t, arrays["water_power"], "C0")
    ax.fill_between(t, 0, arrays["water_power"], color="C0", alpha=0.25)
    energy = float(np.sum(0.5 * (arrays["water_power"][1:] + arrays["water_power"][:-1]) * np.diff(t)))
    ax.set_title(f"{title}: power the water takes (drag and lift), {energy:.4g} J in all")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("qd . D [W]")
    ax.grid(alpha=0.3)
    return save_figure(fig, out / "water_power.png")


def plot_comparison(path: str | Path, rows: list[dict], title: str) -> Path:
    """Bar chart of drag energy, electrical energy and peak torque ratio per plan and problem."""
    keys = [("drag_energy_J", "drag energy [J]"), ("electrical_energy_J", "electrical energy [J]"),
            ("peak_torque_ratio", "peak |tau| / limit")]
    problems = sorted({r["problem"] for r in rows}, key=[r["problem"] for r in rows].index)
    plans = sorted({r["plan"] for r in rows}, key=[r["plan"] for r in rows].index)
    fig, axes = plt.subplots(1, len(keys), figsize=(4.2 * len(keys), 3.8))
    width = 0.8 / len(plans)
    for ax, (key, label) in zip(axes, keys, strict=True):
        for j, plan in enumerate(plans):
            vals = [next((r[key] for r in rows if r["problem"] == pb and r["plan"] == plan), np.nan)
                    for pb in problems]
            ax.bar(np.arange(len(problems)) + j * width, vals, width, label=plan)
        ax.set_xticks(np.arange(len(problems)) + width * (len(plans) - 1) / 2)
        ax.set_xticklabels(problems, fontsize=8)
        ax.set_title(label)
        ax.grid(alpha=0.3, axis="y")
    axes[0].legend(fontsize=8)
    fig.suptitle(title)
    fig.tight_layout()
    return save_figure(fig, Path(path))
