"""All of crabster_plan's matplotlib: figures of the posture study (paper Sec. 4, Figs. 7-8).

matplotlib is imported here and nowhere else, with the non-interactive Agg backend, so the core package
imports without it and plots work on machines without a display. Every figure is written as PNG through
:func:`~crabster_plan.io.atomic.write_atomic`.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np  # noqa: E402
from matplotlib.colors import LogNorm  # noqa: E402
from matplotlib.lines import Line2D  # noqa: E402

from crabster_plan.io.figures import JOINT_COLOURS, plt, save_figure  # noqa: E402

if TYPE_CHECKING:
    from crabster_plan.posture.scara import SliceCheck, SweepResult

def _wrap_into(angle: float, start: float) -> float:
    """``angle`` [deg] moved by whole turns into ``[start, start + 360)``."""
    return start + (angle - start) % 360.0


def plot_sweep(path: str | Path, result: SweepResult, quantity: str,
               paper_marks: Sequence[tuple[str, float, str]] = ()) -> Path:
    """One panel per velocity case, like the paper's Figs. 7 and 8: ``tau`` [N m] of every joint against the
    swept angle [deg]. Sign changes are open circles, least ``|tau|`` triangles, and ``paper_marks``
    ``(velocity, angle_deg, label)`` dotted vertical lines at the paper's stated angles."""
    sweep = result.sweep
    ax0 = sweep.axes[0]
    theta = ax0.angles_deg
    cases = sweep.velocities
    fig, axes = plt.subplots(len(cases), 1, figsize=(7.0, 2.7 * len(cases) + 0.6), sharex=True, squeeze=False)
    for ci, (case, ax) in enumerate(zip(cases, axes[:, 0], strict=True)):
        ax.axhline(0.0, color="0.6", lw=0.8)
        for j, jn in enumerate(result.joints):
            colour = JOINT_COLOURS[j % len(JOINT_COLOURS)]
            ax.plot(theta, result.tau[ci, j], color=colour, lw=1.6, label=f"$\\tau_{{{j + 1}}}$ ({jn})")
            for f in result.find(case.name, jn, "sign_change"):
                ax.plot(f.angle, 0.0, "o", mfc="white", mec=colour, ms=6, zorder=5)
            for f in result.find(case.name, jn, "min_abs"):
                if f.is_global and not f.at_zero:
                    y = np.interp(f.angle, theta, result.tau[ci, j])
                    ax.plot(f.angle, y, "v", color=colour, ms=6, zorder=5)
        for vel, at, label in paper_marks:
            if vel == case.name:
                ax.axvline(at, color="0.35", ls=":", lw=1.2)
                ax.annotate(label, (at, 1.0), xycoords=("data", "axes fraction"), xytext=(3, -12),
                            textcoords="offset points", fontsize=8, color="0.3")
        ax.set_title(f"({chr(ord('a') + ci)}) {case.label[:1].upper() + case.label[1:]}", fontsize=10)
        ax.set_ylabel(f"{quantity} [N m]")
        ax.grid(True, lw=0.4, alpha=0.5)
        ax.legend(fontsize=8, loc="lower right", ncol=len(result.joints))
    last = axes[-1, 0]
    last.set_xlim(theta[0], theta[-1])
    if ax0.to_deg - ax0.from_deg >= 180:
        last.set_xticks(np.arange(ax0.from_deg, ax0.to_deg + 1e-9, 60.0))
    last.set_xlabel(f"angle of joint {ax0.joint} [deg]")
    handles = [Line2D([], [], ls="", marker="o", mfc="white", mec="0.2", label="sign change"),
               Line2D([], [], ls="", marker="v", color="0.2", label="least |tau|")]
    if paper_marks:
        handles.append(Line2D([], [], color="0.35", ls=":", label="paper's angle"))
    fig.legend(handles=handles, loc="lower center", fontsize=8, ncol=len(handles), frameon=False)
    fig.suptitle(sweep.title, fontsize=11)
    fig.tight_layout(rect=(0, 0.025, 1, 1))
    return save_figure(fig, Path(path))


def plot_map(path: str | Path, result: SweepResult, quantity: str,
             lines: Sequence[tuple[SliceCheck, SweepResult]] = ()) -> Path:
    """Heat maps of ``|tau|`` [N m, log scale] of the map's plotted joints for its plotted velocity case over
    the two swept angles [deg], with the zero line of ``tau`` of ``plot.zero_of`` (dashed), the 1-D sweeps
    that lie in the map (``lines``, from :func:`~crabster_plan.posture.scara.map_slices`) with their points of
    least ``|tau|``, and the map's own least ``|tau|`` (star)."""
    sweep = result.sweep
    spec = sweep.plot
    a0, a1 = sweep.axes
    x, y = a0.angles_deg, a1.angles_deg
    ci = result.case(spec.velocity)
    case = sweep.velocities[ci]
    fig, axes = plt.subplots(1, len(spec.joints), figsize=(6.2 * len(spec.joints), 6.4), squeeze=False)
    # pixel edges: each grid angle is the centre of its pixel
    extent = (x[0] - a0.step_deg / 2, x[-1] + a0.step_deg / 2,
              y[0] - a1.step_deg / 2, y[-1] + a1.step_deg / 2)
    for ax, jn in zip(axes[0], spec.joints, strict=True):
        j = result.joints.index(jn)
        mag = np.abs(result.tau[ci, j]).T  # rows = second axis (y)
        positive = mag[mag > 0]
        # Floor at 1e-3 of the peak: exact zeros would otherwise stretch the log scale over decades of
        # round-off.
        norm = LogNorm(vmin=max(positive.min(), 1e-3 * mag.max()), vmax=mag.max()) if positive.size else None
        im = ax.imshow(np.maximum(mag, norm.vmin if norm else 0.0), origin="lower", extent=extent,
                       aspect="equal", cmap="viridis", norm=norm, interpolation="nearest")
        fig.colorbar(im, ax=ax, shrink=0.82, label=f"|{quantity}_{jn}| [N m]")
        handles = []
        if spec.zero_of is not None:
            z = result.tau[ci, result.joints.index(spec.zero_of)].T
            if z.min() < 0 < z.max():
                ax.contour(x, y, z, levels=[0.0], colors="white", linestyles="--", linewidths=1.2)
                handles.append(Line2D([], [], color="white", ls="--", label=f"{quantity}_{spec.zero_of} = 0"))
        for k, (s, line) in enumerate(lines):
            colour = ("tab:red", "tab:orange", "magenta", "cyan")[k % 4]
            along = sweep.axes[s.varying]
            if s.varying == 0:
                ax.axhline(s.fixed_deg, color=colour, lw=1.4)
            else:
                ax.axvline(s.fixed_deg, color=colour, lw=1.4)
            handles.append(Line2D([], [], color=colour,
                                  label=f"sweep {s.line} ({s.fixed_joint} = {s.fixed_deg:g})"))
            if case.name in [c.name for c in line.sweep.velocities]:
                for f in line.find(case.name, jn, "min_abs"):
                    if f.is_global:
                        t = _wrap_into(f.angle, along.from_deg - along.step_deg / 2)
                        px, py = (t, s.fixed_deg) if s.varying == 0 else (s.fixed_deg, t)
                        ax.plot(px, py, "v", color=colour, mec="black", ms=8, zorder=6)
        for f in result.find(case.name, jn, "min_abs"):
            ax.plot(*f.angles_deg, "*", color="white", mec="black", ms=13, zorder=7)
            handles.append(Line2D([], [], ls="", marker="*", color="white", mec="black", ms=10,
                                  label=f"least |{quantity}_{jn}| on the map ({f.value:.3g})"))
        handles.append(Line2D([], [], ls="", marker="v", color="0.5", mec="black",
                              label="least |tau| along a sweep"))
        ax.set_xlabel(f"{a0.joint} [deg]")
        ax.set_ylabel(f"{a1.joint} [deg]")
        for axis, a, set_ticks in ((x, a0, ax.set_xticks), (y, a1, ax.set_yticks)):
            set_ticks(np.arange(a.from_deg, a.to_deg + 1e-9, 60.0) if a.to_deg - a.from_deg >= 180
                      else axis[::max(1, len(axis) // 6)])
        ax.set_xlim(extent[0], extent[1])
        ax.set_ylim(extent[2], extent[3])
        ax.set_title(f"|{quantity}_{jn}|, {case.label}", fontsize=10)
        # A grey legend box, so that the white zero line's entry shows.
        ax.legend(handles=handles, fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.11), ncol=2,
                  facecolor="0.72", framealpha=1.0)
    held = ", ".join(f"{jn} = {sweep.posture[i] * 180 / np.pi:g}°" for i, jn in enumerate(result.joints)
                     if i not in (a0.index, a1.index))
    fig.suptitle(f"{sweep.title}" + (f" ({held})" if held else ""), fontsize=11)
    fig.tight_layout()
    return save_figure(fig, Path(path))


# ---- planned trajectories ---------------------------------------------------------------------------------
def plot_trajectory(out_dir: str | Path, arrays: dict, names: Sequence[str], title: str,
                    knot_t: np.ndarray | None = None, limits: dict | None = None) -> list[Path]:
    """Joint angles, rates and torques; the torque breakdown per joint; the power the water takes.

    ``arrays`` as :func:`crabster_plan.plan.export.sample_outputs` returns them (SI units); ``limits`` may hold
    ``torque`` and ``velocity`` bound arrays [N m, rad/s] drawn as dashed lines."""
    out = Path(out_dir)
    t = arrays["t"]
    limits = limits or {}
    paths = []
    fig, axes = plt.subplots(3, 1, figsize=(8, 8.5), sharex=True)
    for ax, key, label, scale in ((axes[0], "q", "angle [deg]", 180 / np.pi),
                                  (axes[1], "qd", "rate [deg/s]", 180 / np.pi),
                                  (axes[2], "tau", "torque [N m]", 1.0)):
        for i, nm in enumerate(names):
            line, = ax.plot(t, arrays[key][i] * scale, label=nm)
            lim = limits.get({"qd": "velocity", "tau": "torque"}.get(key, ""), None)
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
    paths.append(save_figure(fig, out / "joints.png"))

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
    paths.append(save_figure(fig, out / "torque_breakdown.png"))

    fig, ax = plt.subplots(figsize=(8, 3.2))
    ax.plot(t, arrays["water_power"], "C0")
    ax.fill_between(t, 0, arrays["water_power"], color="C0", alpha=0.25)
    energy = float(np.sum(0.5 * (arrays["water_power"][1:] + arrays["water_power"][:-1]) * np.diff(t)))
    ax.set_title(f"{title}: power the water takes (drag and lift), {energy:.4g} J in all")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("qd . D [W]")
    ax.grid(alpha=0.3)
    paths.append(save_figure(fig, out / "water_power.png"))
    return paths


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
