"""Figures of planned and retimed trajectories and of plan comparisons.

matplotlib is imported with the non-interactive Agg backend, so plots work on machines without a display; the
run functions import this module lazily, so the core package imports without it. Every figure is written as PNG
through :func:`~crabster_plan.io.atomic.write_atomic`.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np  # noqa: E402

from crabster_plan.io.figures import JOINT_COLOURS, limit_panel, plt, save_figure  # noqa: E402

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
    return save_figure(joints_figure(arrays, names, title, knot_t, limits), out / "joints.png")


def joints_figure(arrays: dict, names: Sequence[str], title: str, knot_t=None, limits: dict | None = None):
    """Angles [deg], rates [deg/s] and torques [N m] per joint, and where ``arrays`` holds ``envelope_ratio``
    (n x K, :func:`crabster_plan.model.actuators.envelope_ratio`) the torque-speed envelope ratio. The rate and
    torque panels are scaled to the motion; their limits (``limits["velocity"]`` [rad/s], ``limits["torque"]``
    [N m]) are drawn and labelled per joint where they fall inside (:func:`~crabster_plan.io.figures.limit_panel`)
    and the worst ratio of every joint is written in the panel. Returns the figure (not saved)."""
    limits = limits or {}
    t = arrays["t"]
    n = len(names)
    inf = np.full(n, np.inf)
    env = arrays.get("envelope_ratio")
    has_env = env is not None and np.any(np.isfinite(env))
    rows = 4 if has_env else 3
    fig, axes = plt.subplots(rows, 1, figsize=(9.5, 2.6 * rows + 0.9), sharex=True, layout="constrained")
    colours = JOINT_COLOURS
    ax = axes[0]
    for i, nm in enumerate(names):
        ax.plot(t, np.degrees(arrays["q"][i]), color=colours[i % len(colours)], lw=1.4, label=nm)
    if knot_t is not None:  # a rug of the collocation points' times along the bottom of the angle panel
        ax.plot(knot_t, np.full(len(knot_t), 0.015), "|", color="k", ms=5, mew=0.6,
                transform=ax.get_xaxis_transform(), label="collocation points (times)")
    ax.set_ylabel("angle [deg]")
    limit_panel(axes[1], t, arrays["qd"], names, limits.get("velocity", inf), colours, scale=180 / np.pi,
                unit="rate [deg/s]")
    limit_panel(axes[2], t, arrays["tau"], names, limits.get("torque", inf), colours, unit="torque [N m]")
    if has_env:
        a = axes[3]
        for i, nm in enumerate(names):
            if np.any(np.isfinite(env[i])):
                a.plot(t, np.clip(env[i], 0, 10), color=colours[i % len(colours)], lw=1.4, label=nm)
        worst = float(np.nanmax(np.where(np.isfinite(env), env, np.nan)))
        a.axhline(1.0, color="C3", ls="--", lw=1.0, label="envelope (ratio 1)", gid="limit")
        a.set_ylim(0, max(1.1, 1.1 * min(worst, 10)))
        a.set_ylabel("|tau| / envelope")
        a.set_title(f"torque-speed envelope: worst {worst:.2f} = |tau| / (stall (1 - |qd| / no-load)); above 1 the "
                    "actuator cannot deliver it", loc="left", fontsize=7, gid="ratios")
    for a in axes:
        a.grid(alpha=0.3)
    handles, labels = axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="outside lower center", ncol=min(len(labels), 7), fontsize=8)
    axes[-1].set_xlabel("time [s]")
    fig.suptitle(f"{title}: joint motion (dashed: limits, labelled on the right; thick: where a limit binds)",
                 fontsize=11)
    return fig


def _plot_breakdown(out: Path, arrays: dict, names: Sequence[str], title: str) -> Path:
    t = arrays["t"]
    n = len(names)
    fig, axes = plt.subplots(n, 1, figsize=(8, 1.9 * n + 1), sharex=True, squeeze=False, layout="constrained")
    for i, nm in enumerate(names):
        ax = axes[i, 0]
        ax.plot(t, arrays["tau"][i], "k", lw=1.6, label="tau")
        for key, lab in (("tau_inertial", "inertial M qdd + C qd"), ("D_drag", "drag D"),
                         ("D_lift", "lift D"), ("tau_gravity_buoyancy", "gravity-buoyancy G")):
            ax.plot(t, arrays[key][i], lw=1, label=lab)
        ax.set_ylabel(f"{nm}\n[N m]", fontsize=8)
        ax.grid(alpha=0.3)
    handles, labels = axes[0, 0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="outside upper center", ncol=5, fontsize=7)
    axes[-1, 0].set_xlabel("time [s]")
    fig.suptitle(f"{title}: torque breakdown")
    return save_figure(fig, out / "torque_breakdown.png")


def _plot_water_power(out: Path, arrays: dict, title: str) -> Path:
    t = arrays["t"]
    fig, ax = plt.subplots(figsize=(8, 3.2), layout="constrained")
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
