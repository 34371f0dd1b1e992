"""Figures of a swimming stroke: thrust over the period, the paddle's angle of attack, joints, postures.

matplotlib stays here (and in :mod:`.plots`); every figure is written atomically as PNG.
"""

from __future__ import annotations

from pathlib import Path

import casadi as ca
import numpy as np

from crabster_plan.io.figures import JOINT_COLOURS, plot_stick_strip, plt, save_figure
from crabster_plan.model.points import feathering_joints, leg_points_body
from crabster_plan.motion.trajectory import period_mean
from crabster_plan.stroke.transcription import base_pose


def plot_stroke(out_dir: Path, problem, ev, baseline=None, exact=None, group: str | None = None) -> list[Path]:
    """``thrust.png``, ``angle_of_attack.png``, ``joints.png``, ``postures.png`` (the first reference leg) and
    ``posture_strip.png`` (all legs at eight phases) into ``out_dir``. ``group`` ``"curves"`` or ``"postures"``:
    only the first three or the last two (drawn in two processes, :mod:`crabster_plan.io.drawing`)."""
    out = Path(out_dir)
    paths = []
    if group in (None, "curves"):
        paths += [plot_thrust(out / "thrust.png", problem, ev, baseline),
                  plot_incidence(out / "angle_of_attack.png", problem, ev, baseline),
                  plot_joints(out / "joints.png", problem, ev)]
    if exact is not None and group in (None, "postures"):
        chains = leg_chains(problem, ev, exact)
        ref = problem.references[0]
        idx = np.linspace(0, ev.motion.t.size - 1, 9).round().astype(int)
        pts = np.array([chains[ref.name][k] for k in idx])
        paths.append(plot_stick_strip(out / "postures.png", pts, ev.motion.t[idx], f"{problem.name} ({ref.name})",
                                      problem.seabed_z))
        paths.append(plot_posture_strip(out / "posture_strip.png", problem, ev, chains))
    return paths


def leg_chains(problem, ev, exact) -> dict:
    """Per leg, the frame origins (K, 3, n + 1) [m, body frame] at every sample of the period."""
    out = {}
    for sl in problem.legs:
        model = exact.models.of[sl.name]
        R, pb = base_pose(sl.leg)
        q = ca.SX.sym("q", model.n)
        f = ca.Function("origins", [q], [ca.mtimes(ca.DM(R), leg_points_body(model, q, "frames"))])
        Q = ev.motion.q[sl.name]
        out[sl.name] = np.array([np.asarray(f(Q[:, k])) + pb[:, None] for k in range(Q.shape[1])])
    return out


def plot_posture_strip(path: Path, problem, ev, chains: dict, count: int = 8) -> Path:
    """A strip of the whole stroke: every paddling leg at ``count`` phases of one period, top view (x-y) above,
    side view (x-z) below, body frame, with the body's outline and the seabed; the colour of each leg is its
    thrust at that instant (blue pulling back, red pushing)."""
    t = ev.motion.t
    idx = np.linspace(0, t.size - 1, count + 1).round().astype(int)[:-1]
    fig, axes = plt.subplots(2, count, figsize=(2.1 * count, 5.2), squeeze=False)
    allp = np.concatenate([P.transpose(1, 0, 2).reshape(3, -1) for P in chains.values()], axis=1)
    lo, hi = allp.min(axis=1) - 0.2, allp.max(axis=1) + 0.2
    body_size = problem.robot.body.size if problem.robot.body is not None else None
    if body_size is not None:
        lo = np.minimum(lo, -np.asarray(body_size) / 2 - 0.1)
        hi = np.maximum(hi, np.asarray(body_size) / 2 + 0.1)
    if problem.seabed_z is not None:
        lo[2] = min(lo[2], problem.seabed_z - 0.1)
    d = np.array(problem.direction)
    fmax = max(float(np.max(np.abs(d @ F))) for F in ev.force.values()) or 1.0
    cmap = plt.get_cmap("coolwarm")
    body = problem.robot.body
    for c, k in enumerate(idx):
        top, side = axes[0, c], axes[1, c]
        if body is not None:
            lx, ly, lz = body.size
            top.add_patch(plt.Rectangle((-lx / 2, -ly / 2), lx, ly, fill=False, color="grey", lw=1))
            side.add_patch(plt.Rectangle((-lx / 2, -lz / 2), lx, lz, fill=False, color="grey", lw=1))
        for name, P in chains.items():
            col = cmap(0.5 + 0.5 * float(d @ ev.force[name][:, k]) / fmax)
            top.plot(P[k, 0], P[k, 1], "-o", color=col, ms=2, lw=2)
            side.plot(P[k, 0], P[k, 2], "-o", color=col, ms=2, lw=2)
        if problem.seabed_z is not None:
            side.axhline(problem.seabed_z, color="saddlebrown", lw=2)
        top.set_title(f"t = {t[k]:.2f} s", fontsize=9)
        top.set_xlim(lo[0], hi[0])
        top.set_ylim(lo[1], hi[1])
        side.set_xlim(lo[0], hi[0])
        side.set_ylim(lo[2], hi[2])
        for ax in (top, side):
            ax.set_aspect("equal", adjustable="box")
            ax.grid(alpha=0.3)
            ax.tick_params(labelsize=7)
    axes[0, 0].set_ylabel("y [m] (top view)")
    axes[1, 0].set_ylabel("z [m] (side view)")
    sm = plt.cm.ScalarMappable(cmap=cmap, norm=plt.Normalize(-fmax, fmax))
    fig.colorbar(sm, ax=axes, label="leg thrust along d [N]", shrink=0.8)
    fig.suptitle(f"{problem.name}: one period of the stroke (body frame)")
    return save_figure(fig, path)


def leg_styles(problem) -> dict[str, dict]:
    """One colour per leg and a line style per side (left solid, right dashed, others dash-dot), so that the legs
    of a mirror-symmetric stroke, whose curves coincide, stay visible one over the other."""
    out = {}
    for k, sl in enumerate(problem.legs):
        name = sl.name.lower()
        ls = "-" if "left" in name else "--" if "right" in name else "-."
        out[sl.name] = {"color": JOINT_COLOURS[k % len(JOINT_COLOURS)], "ls": ls, "lw": 1.6 if ls == "-" else 1.3}
    return out


def _direction_text(d) -> str:
    return f"d = ({', '.join(f'{v:.3g}' for v in d)})"


def plot_thrust(path: Path, problem, ev, baseline=None) -> Path:
    return save_figure(thrust_figure(problem, ev, baseline), path)


def thrust_figure(problem, ev, baseline=None):
    """Thrust ``d . F`` [N] of each leg and of all legs over the period (``d`` the problem's unit thrust
    direction, body frame; ``F`` the hydrodynamic force of a leg on the body), and the total force's body-frame
    components. Returns the figure (not saved)."""
    d = np.array(problem.direction)
    fig, axes = plt.subplots(2, 1, figsize=(9.5, 7), sharex=True, layout="constrained")
    t = ev.motion.t
    styles = leg_styles(problem)
    for k, F in ev.force.items():
        axes[0].plot(t, d @ F, label=f"{k} (mean {float(period_mean(t, d @ F)):.1f} N)", **styles[k])
    axes[0].plot(t, d @ ev.total_force, "k", lw=2.2, label=f"all legs (mean {ev.mean_thrust:.1f} N)")
    axes[0].axhline(ev.mean_thrust, color="k", ls=":", lw=1, label="mean of all legs")
    if baseline is not None:
        axes[0].plot(baseline.motion.t, d @ baseline.total_force, color="grey", ls="--", lw=1.5,
                     label=f"sinusoidal baseline, all legs (mean {baseline.mean_thrust:.1f} N)")
    axes[0].set_ylabel("thrust d . F [N]")
    axes[0].set_title(f"thrust = d . F: the legs' hydrodynamic force F along the swimming direction "
                      f"{_direction_text(d)} (body frame); positive pushes the body along d.\nLeft legs solid, right "
                      "legs dashed (a mirror leg's curve lies on its twin's)", fontsize=8, loc="left")
    axes[0].legend(fontsize=7, ncol=2)
    axes[0].grid(alpha=0.3)
    for i, a in enumerate("xyz"):
        axes[1].plot(t, ev.total_force[i], lw=1.4, ls=("-", "--", "-.")[i],
                     label=f"all legs F_{a} (mean {ev.mean_force[i]:.1f} N)")
    axes[1].set_ylabel("force on the body [N, body frame]")
    axes[1].set_title("the legs' total hydrodynamic force, body-frame components", fontsize=8, loc="left")
    axes[1].set_xlabel("time in the period [s]")
    axes[1].legend(fontsize=7)
    axes[1].grid(alpha=0.3)
    fig.suptitle(f"{problem.name}: thrust over one period (exact model)")
    return fig


def plot_incidence(path: Path, problem, ev, baseline=None) -> Path:
    return save_figure(incidence_figure(problem, ev, baseline), path)


def incidence_figure(problem, ev, baseline=None):
    """The paddle's incidence at mid-length [deg] per leg (90 broadside, 0 edge-on) with the first leg's thrust on
    the right axis, and the feathering (roll) joints [deg]. Returns the figure (not saved)."""
    fig, axes = plt.subplots(2, 1, figsize=(9.5, 7), sharex=True, layout="constrained")
    t = ev.motion.t
    styles = leg_styles(problem)
    for sl in problem.legs:
        k = sl.name
        axes[0].plot(t, np.degrees(ev.incidence[k]), label=f"{k} incidence", **styles[k])
        for j in feathering_joints(sl.leg):
            axes[1].plot(t, np.degrees(ev.motion.q[k][j]), label=f"{k}.{sl.leg.joint_names[j]}", **styles[k])
    k0 = problem.legs[0].name
    if baseline is not None:
        axes[0].plot(baseline.motion.t, np.degrees(baseline.incidence[k0]), color="grey", ls=":", lw=1.6,
                     label=f"{k0} incidence, sinusoidal baseline")
    axes[0].set_ylabel("paddle incidence [deg]\n(90 broadside, 0 edge-on)")
    axes[0].set_ylim(-5, 95)
    axes[0].grid(alpha=0.3)
    ax2 = axes[0].twinx()
    d = np.array(problem.direction)
    ax2.plot(t, d @ ev.force[k0], color="k", lw=0.9, alpha=0.45, label=f"{k0} thrust d . F (right axis)")
    ax2.set_ylabel(f"thrust of {k0} [N]")
    h0, l0 = axes[0].get_legend_handles_labels()
    h2, l2 = ax2.get_legend_handles_labels()
    axes[0].legend(h0 + h2, l0 + l2, fontsize=7, ncol=2, loc="upper center", bbox_to_anchor=(0.5, -0.06),
                   framealpha=0.9)
    axes[0].set_title("incidence of the paddle's mid-length strip to the flow it meets.\nLeft legs solid, right legs "
                      "dashed (a mirror leg's curve lies on its twin's)", fontsize=8, loc="left")
    axes[1].set_ylabel("feathering (roll) joint [deg]")
    axes[1].set_xlabel("time in the period [s]")
    axes[1].legend(fontsize=7, ncol=2)
    axes[1].grid(alpha=0.3)
    fig.suptitle(f"{problem.name}: the paddle's angle of attack (exact model)")
    return fig


def plot_joints(path: Path, problem, ev) -> Path:
    refs = problem.references
    fig, axes = plt.subplots(len(refs), 2, figsize=(10, 3.4 * len(refs) + 0.4), squeeze=False, layout="constrained")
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
    return save_figure(fig, path)
