"""Figure helpers every task's plots share: matplotlib with the non-interactive Agg backend, an atomic PNG
writer, and the figures of things below the tasks (stick figures of a leg, a retimed path against its limits).

matplotlib is imported only by figure modules (this one and each task's ``plots``), which the task's ``run``
imports lazily: the physics, the solver machinery and the commands that draw nothing load without it.
Figures take results (arrays, result objects) and never compute anything of the model.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from crabster_plan.io.atomic import write_atomic  # noqa: E402

DPI = 130
JOINT_COLOURS = ("tab:blue", "tab:orange", "tab:green", "tab:red", "tab:purple", "tab:brown")


def save_figure(fig, path: str | Path) -> Path:
    """Write ``fig`` as PNG to ``path`` atomically and close it."""
    try:
        return write_atomic(Path(path), lambda p: fig.savefig(p, format="png", dpi=DPI))
    finally:
        plt.close(fig)


def plot_stick_strip(path: str | Path, points: np.ndarray, times: np.ndarray, title: str,
                     seabed_z: float | None = None) -> Path:
    """Stick figures of the leg at several times, side (x-z) and top (x-y) views, body frame [m].

    ``points`` (K, 3, m): the chain's frame origins from the base to the foot at the K ``times``."""
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.6))
    cmap = plt.get_cmap("viridis")
    for k in range(points.shape[0]):
        c = cmap(k / max(1, points.shape[0] - 1))
        P = points[k]
        axes[0].plot(P[0], P[2], "-o", color=c, ms=2.5, lw=1.5)
        axes[1].plot(P[0], P[1], "-o", color=c, ms=2.5, lw=1.5)
    for ax, (a, b) in zip(axes, (("x", "z"), ("x", "y")), strict=True):
        ax.set_xlabel(f"{a} body frame [m]")
        ax.set_ylabel(f"{b} body frame [m]")
        ax.set_aspect("equal", adjustable="datalim")
        ax.grid(alpha=0.3)
    if seabed_z is not None:
        axes[0].axhline(seabed_z, color="saddlebrown", lw=2, label="seabed")
        axes[0].legend(fontsize=8)
    sm = plt.cm.ScalarMappable(cmap=cmap, norm=plt.Normalize(times[0], times[-1]))
    fig.colorbar(sm, ax=axes, label="time [s]", shrink=0.85)
    axes[0].set_title("side view")
    axes[1].set_title("top view")
    fig.suptitle(f"{title}: postures")
    return save_figure(fig, Path(path))


# ---- joint curves against their limits (joints.png, retimed_limits.png) -------------------------------------
BIND = 0.98  # a limit "binds" where a joint comes within 2 % of it


def limit_panel(ax, t: np.ndarray, values: np.ndarray, names: Sequence[str], limits, colours: Sequence[str],
                scale: float = 1.0, unit: str = "", fit: str = "motion", lw: float = 1.4) -> np.ndarray:
    """Curves ``values`` (n x K, SI) times ``scale`` against their symmetric limits ``limits`` (n,; inf: none).

    ``fit`` "motion": the axis spans the motion (1.15 x the largest |value|) and a limit is drawn only where it
    falls inside it; "limits": the axis also spans every finite limit. Each limit line is dashed in its joint's
    colour, labelled at the right margin with the joints it belongs to (joints sharing a value share one line and
    one label, so none hides under another), marked "binds" where a joint reaches 98 % of it, and the stretches
    where it binds are over-drawn thick. The worst |value| / limit of every joint is written in the panel; limits
    beyond the axis are named there. Returns the peak ratios (n,; NaN without a limit)."""
    v = np.atleast_2d(np.asarray(values, float)) * scale
    lim = np.broadcast_to(np.asarray(limits, float), (v.shape[0],)) * scale
    peak = np.max(np.abs(v), axis=1)
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where(np.isfinite(lim) & (lim > 0), peak / lim, np.nan)
    for i, nm in enumerate(names):
        ax.plot(t, v[i], color=colours[i % len(colours)], lw=lw, label=nm)
    span = 1.15 * max(float(np.max(peak)), 1e-9)
    if fit == "limits" and np.any(np.isfinite(lim)):
        span = max(span, 1.08 * float(np.max(lim[np.isfinite(lim)])))
    ax.set_ylim(-span, span)
    shown = sorted((i for i in range(v.shape[0]) if np.isfinite(lim[i]) and lim[i] <= span), key=lambda i: lim[i])
    groups: list[list[int]] = []
    for i in shown:
        if groups and np.isclose(lim[i], lim[groups[-1][0]], rtol=1e-6):
            groups[-1].append(i)
        else:
            groups.append([i])
    labels = []
    for g in groups:
        L = lim[g[0]]
        who = ", ".join(names[i] for i in g)
        binds = any(ratio[i] >= BIND for i in g)
        colour = colours[g[0] % len(colours)] if len(g) == 1 else "0.25"
        for sgn in (1, -1):
            ax.axhline(sgn * L, color=colour, ls="--", lw=1.3 if binds else 0.8, label=f"limit {who}", gid="limit")
        for i in g:
            if ratio[i] >= BIND:
                ax.plot(t, np.where(np.abs(v[i]) >= BIND * L, v[i], np.nan), color=colours[i % len(colours)],
                        lw=5, alpha=0.35, solid_capstyle="butt")
        labels.append([(L + span) / (2 * span), f"{who} ±{L:.3g}{' binds' if binds else ''}", colour])
    gap = 0.075  # the labels pushed apart, upwards, in axes fractions
    for k in range(1, len(labels)):
        labels[k][0] = max(labels[k][0], labels[k - 1][0] + gap)
    for y, text, colour in labels:
        ax.text(1.01, y, text, transform=ax.transAxes, color=colour, fontsize=7, va="center", ha="left", gid="limit")
    parts = [f"{nm} {ratio[i]:.2f}" for i, nm in enumerate(names) if np.isfinite(ratio[i])]
    off = [names[i] for i in range(v.shape[0]) if np.isfinite(lim[i]) and lim[i] > span]
    if parts:
        note = "peak / limit: " + ", ".join(parts)
        if off:
            note += f"\n(off scale, not drawn: limit of {', '.join(off)})"
        ax.set_title(note, loc="left", fontsize=7, gid="ratios")
    if unit:
        ax.set_ylabel(unit)
    return ratio


def torque_jumps(t: np.ndarray, tau: np.ndarray, limit: float = np.inf, rel: float = 0.1, rel_limit: float = 0.01,
                 factor: float = 10.0) -> list[tuple[float, float]]:
    """Steps of one joint's torque between neighbouring samples that are jumps rather than slopes: larger than
    ``rel`` of its largest |tau|, ``rel_limit`` of its torque ``limit`` [N m] and ``factor`` times its median
    step. [(time [s] mid-step, step [N m])]."""
    step = np.diff(np.asarray(tau, float))
    if step.size < 3:
        return []
    mag = np.abs(step)
    floor = max(rel * float(np.max(np.abs(tau))), factor * float(np.median(mag)),
                rel_limit * limit if np.isfinite(limit) else 0.0)
    ts = np.asarray(t, float)
    out: list[tuple[float, float]] = []
    last = -2
    for k in np.where(mag > floor)[0]:  # one jump spread over neighbouring steps counts once, its largest step
        if k == last + 1 and abs(step[k]) <= abs(out[-1][1]):
            last = k
            continue
        if k == last + 1:
            out.pop()
        out.append((0.5 * (ts[k] + ts[k + 1]), float(step[k])))
        last = k
    return out


# ---- retimed trajectories -----------------------------------------------------------------------------------
RETIME_FIGURES = ("phase_plane", "retimed_limits")


def plot_retime(out_dir: str | Path, result, names: Sequence[str], title: str = "",
                only: Sequence[str] = RETIME_FIGURES) -> list[Path]:
    """Phase plane (path speed against path position with the limit curves) and torque, speed and
    torque-speed envelope against their limits, from a :class:`crabster_plan.motion.retime.RetimeResult`.
    ``only``: which of :data:`RETIME_FIGURES` to draw (``<name>.png`` each)."""
    out = Path(out_dir)
    paths = []
    if "phase_plane" in only:
        paths.append(_plot_phase_plane(out, result))
    if "retimed_limits" in only:
        paths.append(_plot_retimed_limits(out, result, names, title))
    return paths


def _plot_phase_plane(out: Path, result) -> Path:
    fig, ax = plt.subplots(figsize=(8, 4))
    if result.controllable_sd.size:
        ax.fill_between(result.s, 0, result.controllable_sd, color="0.9", label="controllable set (can still stop)")
        ax.plot(result.s, result.fastest_sd, "C3--", lw=1, label="time-optimal profile")
    ax.plot(result.s, result.sd, "C0", lw=1.8, label=f"retimed profile, {result.duration:.4g} s")
    ax.set_xlabel("path position s [-]")
    ax.set_ylabel("path speed ds/dt [1/s]")
    ax.set_title(f"phase plane (fastest admissible {result.minimum_duration:.4g} s)")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    return save_figure(fig, out / "phase_plane.png")


def _plot_retimed_limits(out: Path, result, names: Sequence[str], title: str) -> Path:
    return save_figure(retimed_limits_figure(result, names, title), out / "retimed_limits.png")


def retimed_limits_figure(result, names: Sequence[str], title: str = ""):
    """Per joint, torque [N m] with its limit and torque-speed envelope, and speed [deg/s, as joints.png] with
    its limit, on the retiming's fine check grid; jumps in torque (where the path acceleration switches, TOPP-RA's
    piecewise-constant ``sdd``) marked with a triangle and their size. Returns the figure (not saved)."""
    c = result.check
    t, tau, qd = c["t"], c["tau"], c["qd"]
    lim = result.limits
    n = len(names)
    height = 1.9 * n + 1.2
    fig, axes = plt.subplots(n, 2, figsize=(11, height), sharex=True, squeeze=False)
    # fixed margins (inches), not the constrained layout: it took 0.45 s of this figure's 0.97 s on the rear
    # swing, on the solve's critical path (drawn after the retiming); room on the right of each column for the
    # limit labels, two lines of title on top
    fig.subplots_adjust(left=0.8 / 11, right=1 - 1.35 / 11, top=1 - 0.75 / height, bottom=0.5 / height,
                        wspace=0.5, hspace=0.12)
    jumps_all = []
    for i, nm in enumerate(names):
        a0, a1 = axes[i, 0], axes[i, 1]
        colour = JOINT_COLOURS[i % len(JOINT_COLOURS)]
        limit_panel(a0, t, tau[i][None], [nm], [lim.torque[i]], [colour], unit=f"{nm}\n[N m]", fit="limits")
        stall, nl = lim.stall[i], lim.no_load[i]
        if np.isfinite(stall) and np.isfinite(nl):
            env = stall * np.clip(1 - np.abs(qd[i]) / nl, 0, None)
            a0.plot(t, env, color="0.4", lw=0.8, ls=":")
            a0.plot(t, -env, color="0.4", lw=0.8, ls=":")
        jumps = torque_jumps(t, tau[i], lim.torque[i])
        for tj, step in jumps:  # every jump marked; the largest one named, with the count of the others
            k = int(np.searchsorted(t, tj))
            a0.plot([tj], [float(tau[i][min(k, tau.shape[1] - 1)])], "v", color="C3", ms=5, gid="jump")
            jumps_all.append((nm, tj, step))
        if jumps:
            tj, step = max(jumps, key=lambda j: abs(j[1]))
            more = f" (+{len(jumps) - 1} more)" if len(jumps) > 1 else ""
            a0.annotate(f"jump {step:+.3g} N m at {tj:.2f} s{more}", (tj, float(np.interp(tj, t, tau[i]))),
                        xytext=(0, 10), textcoords="offset points", fontsize=7, color="C3", ha="center",
                        bbox={"facecolor": "white", "alpha": 0.8, "edgecolor": "none", "pad": 1})
        limit_panel(a1, t, qd[i][None], [nm], [lim.velocity[i]], [colour], scale=180 / np.pi, unit="[deg/s]",
                    fit="limits")
        for a in (a0, a1):
            a.grid(alpha=0.3)
            a.yaxis.label.set_fontsize(8)
    axes[-1, 0].set_xlabel("time [s]")
    axes[-1, 1].set_xlabel("time [s]")
    count = len(jumps_all)
    jump_note = (f"; {count} torque jump{'s' if count > 1 else ''} where the path acceleration switches" if count
                 else "; no torque jumps")
    fig.suptitle(f"{title + ': ' if title else ''}retimed trajectory against its limits (exact model), "
                 f"{result.duration:.4g} s{jump_note}\nleft: torque [N m] (dashed: limit, dotted: torque-speed "
                 "envelope, \u25bc: jump); right: joint speed [deg/s] (dashed: limit)", fontsize=10)
    return fig
