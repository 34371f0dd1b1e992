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
    c = result.check
    t, tau, qd = c["t"], c["tau"], c["qd"]
    lim = result.limits
    n = len(names)
    fig, axes = plt.subplots(n, 2, figsize=(10, 1.8 * n + 1), sharex=True, squeeze=False)
    for i, nm in enumerate(names):
        a0, a1 = axes[i, 0], axes[i, 1]
        a0.plot(t, tau[i], "k", lw=1.2)
        tl = lim.torque[i]
        if np.isfinite(tl):
            a0.axhline(tl, color="C3", ls="--", lw=0.8)
            a0.axhline(-tl, color="C3", ls="--", lw=0.8)
        stall, nl = lim.stall[i], lim.no_load[i]
        if np.isfinite(stall) and np.isfinite(nl):
            env = stall * np.clip(1 - np.abs(qd[i]) / nl, 0, None)
            a0.plot(t, env, color="C1", lw=0.8, ls=":")
            a0.plot(t, -env, color="C1", lw=0.8, ls=":")
        a0.set_ylabel(f"{nm}\n[N m]", fontsize=8)
        a1.plot(t, qd[i], "C0", lw=1.2)
        vl = lim.velocity[i]
        if np.isfinite(vl):
            a1.axhline(vl, color="C3", ls="--", lw=0.8)
            a1.axhline(-vl, color="C3", ls="--", lw=0.8)
        a1.set_ylabel("[rad/s]", fontsize=8)
        for a in (a0, a1):
            a.grid(alpha=0.3)
    axes[0, 0].set_title("torque (dashed: limit, dotted: torque-speed envelope)", fontsize=9)
    axes[0, 1].set_title("joint speed (dashed: limit)", fontsize=9)
    axes[-1, 0].set_xlabel("time [s]")
    axes[-1, 1].set_xlabel("time [s]")
    fig.suptitle(f"{title + ': ' if title else ''}retimed trajectory against its limits (exact model)")
    return save_figure(fig, out / "retimed_limits.png")
