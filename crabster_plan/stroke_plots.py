"""Figures of a swimming stroke: thrust over the period, the paddle's angle of attack, joints, postures.

matplotlib stays here (and in :mod:`.plots`); every figure is written atomically as PNG.
"""

from __future__ import annotations

from pathlib import Path

import casadi as ca
import numpy as np

from .planner import leg_points_body
from .plots import _save, plot_stick_strip, plt
from .stroke_transcription import base_pose


def plot_stroke(out_dir: Path, problem, ev, baseline=None, exact=None) -> list[Path]:
    """``thrust.png``, ``angle_of_attack.png``, ``joints.png`` and ``postures.png`` into ``out_dir``."""
    out = Path(out_dir)
    paths = [plot_thrust(out / "thrust.png", problem, ev, baseline),
             plot_incidence(out / "angle_of_attack.png", problem, ev, baseline),
             plot_joints(out / "joints.png", problem, ev)]
    ref = problem.references[0]
    if exact is not None:
        model = exact.models.of[ref.name]
        R, pb = base_pose(ref.leg)
        q = ca.SX.sym("q", model.n)
        f = ca.Function("origins", [q], [ca.mtimes(ca.DM(R), leg_points_body(model, q, "frames"))])
        m = ev.motion
        idx = np.linspace(0, m.t.size - 1, 9).round().astype(int)
        pts = np.array([np.asarray(f(m.q[ref.name][:, k])) + pb[:, None] for k in idx])
        paths.append(plot_stick_strip(out / "postures.png", pts, m.t[idx], f"{problem.name} ({ref.name})",
                                      problem.seabed_z))
    return paths


def plot_thrust(path: Path, problem, ev, baseline=None) -> Path:
    d = np.array(problem.direction)
    fig, axes = plt.subplots(2, 1, figsize=(9, 6.5), sharex=True)
    t = ev.motion.t
    for k, F in ev.force.items():
        axes[0].plot(t, d @ F, lw=1.2, label=f"{k}")
    axes[0].plot(t, d @ ev.total_force, "k", lw=2, label=f"total (mean {ev.mean_thrust:.1f} N)")
    axes[0].axhline(ev.mean_thrust, color="k", ls=":", lw=1)
    if baseline is not None:
        axes[0].plot(baseline.motion.t, d @ baseline.total_force, color="grey", ls="--", lw=1.5,
                     label=f"baseline total (mean {baseline.mean_thrust:.1f} N)")
    axes[0].set_ylabel("thrust along d [N]")
    axes[0].legend(fontsize=8, ncol=2)
    axes[0].grid(alpha=0.3)
    for i, a in enumerate("xyz"):
        axes[1].plot(t, ev.total_force[i], lw=1.3, label=f"total F_{a} (mean {ev.mean_force[i]:.1f} N)")
    axes[1].set_ylabel("hydrodynamic force on the legs [N, body frame]")
    axes[1].set_xlabel("time in the period [s]")
    axes[1].legend(fontsize=8)
    axes[1].grid(alpha=0.3)
    fig.suptitle(f"{problem.name}: thrust over one period (exact model)")
    return _save(fig, path)


def plot_incidence(path: Path, problem, ev, baseline=None) -> Path:
    from .stroke import feathering_joints

    fig, axes = plt.subplots(2, 1, figsize=(9, 6.5), sharex=True)
    t = ev.motion.t
    for sl in problem.legs:
        k = sl.name
        axes[0].plot(t, np.degrees(ev.incidence[k]), lw=1.3, label=k)
        for j in feathering_joints(sl.leg):
            axes[1].plot(t, np.degrees(ev.motion.q[k][j]), lw=1.3, label=f"{k}.{sl.leg.joint_names[j]}")
    if baseline is not None:
        k0 = problem.legs[0].name
        axes[0].plot(baseline.motion.t, np.degrees(baseline.incidence[k0]), color="grey", ls="--",
                     label=f"baseline {k0}")
    axes[0].set_ylabel("paddle incidence [deg]\n(90 broadside, 0 edge-on)")
    axes[0].set_ylim(-5, 95)
    axes[0].legend(fontsize=8, ncol=2)
    axes[0].grid(alpha=0.3)
    ax2 = axes[0].twinx()
    d = np.array(problem.direction)
    ax2.plot(t, d @ ev.force[problem.legs[0].name], color="k", lw=0.8, alpha=0.5)
    ax2.set_ylabel(f"thrust of {problem.legs[0].name} [N] (thin)")
    axes[1].set_ylabel("feathering (roll) joint [deg]")
    axes[1].set_xlabel("time in the period [s]")
    axes[1].legend(fontsize=8, ncol=2)
    axes[1].grid(alpha=0.3)
    fig.suptitle(f"{problem.name}: the paddle's angle of attack (exact model)")
    return _save(fig, path)


def plot_joints(path: Path, problem, ev) -> Path:
    refs = problem.references
    fig, axes = plt.subplots(len(refs), 2, figsize=(10, 3.4 * len(refs)), squeeze=False)
    t = ev.motion.t
    for r, sl in enumerate(refs):
        k = sl.name
        for j, nm in enumerate(sl.leg.joint_names):
            axes[r, 0].plot(t, np.degrees(ev.motion.q[k][j]), label=nm)
            lim = problem.torque_bounds[k][j]
            axes[r, 1].plot(t, ev.tau[k][j] / lim if np.isfinite(lim) else ev.tau[k][j], label=nm)
        axes[r, 0].set_ylabel(f"{k}: q [deg]")
        axes[r, 1].set_ylabel(f"{k}: tau / limit")
        axes[r, 1].axhline(1, color="r", ls=":", lw=1)
        axes[r, 1].axhline(-1, color="r", ls=":", lw=1)
        for ax in axes[r]:
            ax.grid(alpha=0.3)
            ax.legend(fontsize=7)
    for ax in axes[-1]:
        ax.set_xlabel("time in the period [s]")
    fig.suptitle(f"{problem.name}: joints over one period")
    return _save(fig, path)
