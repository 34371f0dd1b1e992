"""Figures of the posture studies: the paper's SCARA curves and maps (``kind: postures``, paper Figs. 7-8), a
leg's maps, best postures and current sweeps (``leg_postures``), whole-robot stances (``stance``).

Figures take results and never run anything; each study's ``run`` is the only caller. matplotlib is imported
through :mod:`crabster_plan.io.figures` (Agg backend, atomic PNGs); the runs import this module lazily, so the
studies' computations import without matplotlib.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from matplotlib.colors import LogNorm
from matplotlib.lines import Line2D

from crabster_plan.io.figures import plt, save_figure
from crabster_plan.model.constants import DEG
from crabster_plan.model.environment import bearing_from
from crabster_plan.model.points import feathering_joints
from crabster_plan.posture.search import UNITS as LEG_UNITS
from crabster_plan.posture.stance import attitude
from crabster_plan.posture.stance_optimise import UNITS as STANCE_UNITS
from crabster_plan.posture.sweep import SweepResult

if TYPE_CHECKING:
    from crabster_plan.model.leg_model import LegModel

# The studies' own result types (posture.leg, posture.scara): not imported, because those studies import this
# module (lazily, when they draw); figures take the results as they come.
BestPosture = CurrentResult = LegPostureProblem = SearchCase = SliceCheck = Any

_COLOURS = ("tab:blue", "tab:orange", "tab:green", "tab:red", "tab:purple", "tab:brown", "tab:pink", "tab:olive")
_JOINT_COLOURS = _COLOURS[:6]


def _chain(model: LegModel, q) -> np.ndarray:
    """Frame origins (3 x n+1) in the leg base frame [m]."""
    return np.asarray(model.frames(np.asarray(q, float))[0], float)


def plot_leg_postures(path: str | Path, model: LegModel, problem: LegPostureProblem,
                      best: Sequence[BestPosture]) -> Path:
    return save_figure(leg_postures_figure(model, problem, best), path)


def leg_postures_figure(model: LegModel, problem: LegPostureProblem, best: Sequence[BestPosture]):
    """The leg in its nominal posture (grey) and, per search case, its best posture
    (:class:`crabster_plan.posture.leg.BestPosture`, as ``searches.csv`` holds them): side view (leg base x-z), top
    view (x-y) where the postures differ in it (else a note: they lie in one vertical plane), and every joint's
    angle [deg] per posture, the feathering (roll) joints hatched, so that the paddle's roll reads at once. The
    value of each posture, its saving and its roll angle are in the legend.
    Returns the figure (not saved)."""
    shown = [(k, c) for k, c in enumerate(best) if np.isfinite(c.saving)]
    leg = problem.robot.leg(problem.leg)
    feather = set(feathering_joints(leg))
    chains = [_chain(model, problem.nominal)] + [_chain(model, c.q) for _, c in shown]
    flat = max(float(np.ptp(P[1])) for P in chains) < 0.01  # every posture in the x-z plane: no top view to see
    fig, axes = plt.subplots(1, 3, figsize=(15, 5.4), layout="constrained",
                             gridspec_kw={"width_ratios": (1.2, 0.8 if flat else 1.0, 1.0)})
    side, top, bars = axes
    P0 = chains[0]

    def roll_of(q) -> str:
        return ", ".join(f"{leg.joint_names[j]} {np.degrees(q[j]):+.0f}°" for j in sorted(feather))

    side.plot(P0[0], P0[2], "-o", color="0.6", lw=3, ms=4, label=f"nominal ({roll_of(problem.nominal)})", zorder=1)
    if not flat:
        top.plot(P0[0], P0[1], "-o", color="0.6", lw=3, ms=4, zorder=1)
    postures = [("nominal", np.asarray(problem.nominal, float), "0.6")]
    for (k, c), P in zip(shown, chains[1:], strict=True):
        colour = _COLOURS[k % len(_COLOURS)]
        name = f"{c.search}{' / ' + c.velocity if c.velocity else ''}"
        side.plot(P[0], P[2], "-o", color=colour, lw=1.6, ms=3,
                  label=f"{name}: {c.value:.3g} ({100 * c.saving:.0f} %), {roll_of(c.q)}")
        if not flat:
            top.plot(P[0], P[1], "-o", color=colour, lw=1.6, ms=3)
        postures.append((name, np.asarray(c.q, float), colour))
    if problem.foot is not None:
        z = problem.foot.height - leg.base_xyz[2]
        side.axhline(z, color="saddlebrown", lw=1.5, ls="--", label="foot height")
    views = ((side, ("x", "z"), "side view"),) + (() if flat else ((top, ("x", "y"), "top view"),))
    for ax, (a, b), title in views:
        ax.set_xlabel(f"{a} leg base frame [m]")
        ax.set_ylabel(f"{b} leg base frame [m]")
        ax.set_aspect("equal", adjustable="datalim")
        ax.grid(alpha=0.3)
        ax.set_title(title, fontsize=10)
    if flat:
        top.axis("off")
        top.text(0.5, 0.5, "top view left out:\nevery posture lies in the leg's\nvertical x-z plane (y spread\n"
                 f"{max(float(np.ptp(P[1])) for P in chains) * 1000:.1f} mm); the side view shows it all",
                 ha="center", va="center", fontsize=9, transform=top.transAxes)
    n = len(leg.joint_names)
    width = 0.8 / len(postures)
    for m, (_name, q, colour) in enumerate(postures):
        x = np.arange(n) + (m - (len(postures) - 1) / 2) * width
        bars_ = bars.bar(x, np.degrees(q[:n]), width, color=colour, edgecolor="k", lw=0.4)
        for j in feather:
            bars_[j].set_hatch("///")
    bars.axhline(0, color="k", lw=0.6)
    bars.set_xticks(np.arange(n))
    bars.set_xticklabels([nm + (" (feathering)" if j in feather else "") for j, nm in enumerate(leg.joint_names)],
                         fontsize=8, rotation=25, ha="right")
    bars.set_ylabel("joint angle [deg]")
    bars.set_title("joint angles of each posture (hatched: feathering)", fontsize=9)
    bars.grid(alpha=0.3, axis="y")
    handles, labels = side.get_legend_handles_labels()
    fig.legend(handles, labels, loc="outside lower center", ncol=2, fontsize=7)
    fig.suptitle(f"{problem.name}: best postures of {problem.leg} (value, saving against nominal, roll angle)",
                 fontsize=11)
    return fig


def plot_leg_sweep(path: str | Path, problem: LegPostureProblem, result: SweepResult,
                   optima: Sequence[SearchCase] = ()) -> Path:
    """A 2-D sweep as a heat map of the quantity over the two swept joints [deg], with the map's least value
    (star), the nominal posture (white circle) and the optimisers' local optima (triangles: their other joints
    may differ from the map's, so they mark where the search ended, not a point of the map). A 1-D sweep as
    the curve of the quantity (and, for torques, of each joint's share) against the swept angle."""
    sw, spec = result, result.sweep
    if len(sw.grids) == 1:
        return _plot_leg_curve(Path(path), problem, result)
    a, b = (g / DEG for g in sw.grids)
    fig, ax = plt.subplots(figsize=(7.2, 6.0))
    step_a = a[1] - a[0] if len(a) > 1 else 1.0
    step_b = b[1] - b[0] if len(b) > 1 else 1.0
    extent = (a[0] - step_a / 2, a[-1] + step_a / 2, b[0] - step_b / 2, b[-1] + step_b / 2)
    im = ax.imshow(sw.value.T, origin="lower", extent=extent, aspect="auto", cmap="viridis", interpolation="nearest")
    unit = LEG_UNITS[spec.quantity]
    fig.colorbar(im, ax=ax, label=f"{spec.quantity}" + (f" [{unit}]" if unit else ""))
    k = np.unravel_index(np.argmin(sw.value), sw.value.shape)
    ax.plot(a[k[0]], b[k[1]], "*", color="white", mec="black", ms=15, label=f"least on the map ({sw.value[k]:.3g})")
    i0, i1 = (problem.joint_names.index(j) for j in sw.names)
    ax.plot(problem.nominal[i0] / DEG, problem.nominal[i1] / DEG, "o", color="white", mec="black", ms=8,
            label=f"nominal ({result.nominal_value:.3g})")
    for c in optima:
        for r, o in enumerate(c.result.optima):
            ax.plot(o.q[i0] / DEG, o.q[i1] / DEG, "^" if r == 0 else "v", color="tab:red" if r == 0 else "tab:orange",
                    mec="black", ms=9 if r == 0 else 6, label=(f"search best ({o.value:.3g})" if r == 0 else
                                                               ("other local optima" if r == 1 else None)))
    ax.set_xlabel(f"{sw.names[0]} [deg]")
    ax.set_ylabel(f"{sw.names[1]} [deg]")
    ax.set_xlim(extent[0], extent[1])
    ax.set_ylim(extent[2], extent[3])
    held = ", ".join(f"{j} = {v / DEG:g}°" for j, v in zip(problem.joint_names, spec.base, strict=True)
                     if j not in sw.names)
    vel = f", {spec.cases[0].label}" if spec.cases else ""
    ax.set_title(f"{spec.name}: {spec.quantity}{vel}\n({held})", fontsize=10)
    ax.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.12), ncol=2, facecolor="0.8")
    fig.tight_layout()
    return save_figure(fig, path)


def _plot_leg_curve(path: Path, problem: LegPostureProblem, result: SweepResult) -> Path:
    sw, spec = result, result.sweep
    x = sw.grids[0] / DEG
    unit = LEG_UNITS[spec.quantity]
    fig, ax = plt.subplots(figsize=(8.0, 4.6))
    ax.plot(x, sw.value, "-", color="black", lw=2.0, label=spec.quantity)
    per_joint = next((v for k, v in sw.parts.items() if k in ("D", "tau") and v.ndim == 2), None)
    if per_joint is not None:
        for r, j in enumerate(problem.joint_names):
            if np.any(per_joint[r] != 0):
                ax.plot(x, per_joint[r], "-", lw=1.1, color=_COLOURS[r % len(_COLOURS)], label=f"{j} component")
    k = int(np.argmin(sw.value))
    ax.plot(x[k], sw.value[k], "*", color="white", mec="black", ms=14, label=f"least ({sw.value[k]:.3g})")
    i0 = problem.joint_names.index(sw.names[0])
    ax.axvline(problem.nominal[i0] / DEG, color="0.5", ls="--", lw=1, label=f"nominal ({result.nominal_value:.3g})")
    ax.axhline(0.0, color="black", lw=0.6)
    ax.set_xlabel(f"{sw.names[0]} [deg]")
    ax.set_ylabel(spec.quantity + (f" [{unit}]" if unit else ""))
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, ncol=2)
    held = ", ".join(f"{j} = {v / DEG:g}°" for j, v in zip(problem.joint_names, spec.base, strict=True)
                     if j != sw.names[0])
    vel = f", {spec.cases[0].label}" if spec.cases else ""
    ax.set_title(f"{spec.name}: {spec.quantity}{vel}\n({held})", fontsize=10)
    fig.tight_layout()
    return save_figure(fig, path)


def plot_leg_currents(path: str | Path, problem: LegPostureProblem, results: Sequence[CurrentResult]) -> Path:
    """Per current sweep: the quantity at the nominal and at the best posture against current speed, one
    line per bearing the current comes from, and the saving."""
    fig, axes = plt.subplots(len(results), 2, figsize=(11, 4.0 * len(results)), squeeze=False)
    for row, r in zip(axes, results, strict=True):
        unit = LEG_UNITS[r.spec.quantity]
        for k, d in enumerate(r.spec.from_deg):
            cs = [c for c in r.cases if abs(bearing_from(c.direction_deg) - d % 360.0) < 1e-9]
            v = [c.speed for c in cs]
            colour = _COLOURS[k % len(_COLOURS)]
            row[0].plot(v, [c.nominal_value for c in cs], "--o", color=colour, ms=3, label=f"nominal, from {d:g}°")
            row[0].plot(v, [c.best.value if c.best else np.nan for c in cs], "-s", color=colour, ms=3,
                        label=f"best, from {d:g}°")
            row[1].plot(v, [100 * c.saving for c in cs], "-o", color=colour, ms=3, label=f"from {d:g}°")
        row[0].set_ylabel(f"{r.spec.quantity}" + (f" [{unit}]" if unit else ""))
        row[1].set_ylabel("saving against nominal [%]")
        for ax in row:
            ax.set_xlabel("current speed [m/s]")
            ax.grid(alpha=0.3)
            ax.legend(fontsize=7)
        row[0].set_title(f"{r.spec.name}", fontsize=10)
    fig.suptitle(f"{problem.name}: best posture of {problem.leg} in a current", fontsize=11)
    fig.tight_layout()
    return save_figure(fig, path)


# ---- the whole robot standing ------------------------------------------------------------------------------
def _robot_world(model, stance) -> tuple[list[np.ndarray], np.ndarray]:
    """Each leg's chain (3 x n+1) and the body's 8 corners (3 x 8), world frame [m] (stance module frames)."""
    R = attitude(stance.roll, stance.pitch)
    q = np.asarray(stance.q, float)
    chains = []
    for sl, m in zip(model.slices, model.legs, strict=True):
        P = np.asarray(m.frames(q[sl])[0], float)
        P = np.array(m.leg.base_xyz).reshape(3, 1) + np.array(m.leg.base_rotation) @ P
        chains.append(R @ P)
    a, b, c = (s / 2 for s in model.robot.body.size)
    corners = np.array([[x, y, z] for x in (-a, a) for y in (-b, b) for z in (-c, c)]).T
    return chains, R @ corners


def plot_stance(path: str | Path, model, result) -> Path:
    """A stance case: top view (world x-y) with the support polygons, the centres of pressure of the nominal
    (grey) and best (colour) stances and the current; side (x-z) and front (y-z) views with the seabed."""
    fig, axes = plt.subplots(1, 3, figsize=(16, 5.4), gridspec_kw={"width_ratios": [1.25, 1, 1]})
    best = result.best
    reps = [("nominal", result.nominal, "0.6")] + ([("best", best.report, "tab:red")] if best else [])
    for label, rep, colour in reps:
        chains, corners = _robot_world(model, rep.stance)
        lw = 2.6 if label == "nominal" else 1.6
        for ax, (i, j) in zip(axes, ((0, 1), (0, 2), (1, 2)), strict=True):
            for P in chains:
                ax.plot(P[i], P[j], "-", color=colour, lw=lw, alpha=0.85)
            hull = np.array([[corners[i].min(), corners[j].min()], [corners[i].max(), corners[j].max()]])
            ax.add_patch(plt.Rectangle(hull[0], *(hull[1] - hull[0]), fill=False, ec=colour, lw=1.0, ls="--"))
        poly = rep.support_polygon
        ring = np.concatenate([poly, poly[:, :1]], axis=1)
        axes[0].plot(ring[0], ring[1], "-", color=colour, lw=1.0)
        axes[0].fill(poly[0], poly[1], color=colour, alpha=0.08)
        if np.all(np.isfinite(rep.centre_of_pressure)):
            axes[0].plot(*rep.centre_of_pressure, "X", color=colour, mec="black", ms=10,
                         label=f"{label}: CoP, margin {rep.tipover_margin:.3f} m, friction usage "
                               f"{rep.friction_usage:.2f}")
        for ax in axes[1:]:
            ax.axhline(-rep.stance.height, color="saddlebrown" if label == "best" else "0.7", lw=1.5)
    cur = np.asarray(result.conditions.current, float)
    if np.linalg.norm(cur[:2]) > 0:
        d = cur[:2] / np.linalg.norm(cur[:2])
        start = -2.2 * d
        axes[0].annotate("", xy=start + 0.8 * d, xytext=start, arrowprops={"arrowstyle": "->", "lw": 2,
                                                                           "color": "tab:blue"})
        axes[0].text(*(start - 0.15 * d), f"{result.case.speed:g} m/s", color="tab:blue", ha="center")
    for ax, (a, b), title in zip(axes, (("x", "y"), ("x", "z"), ("y", "z")), ("top", "side", "front"), strict=True):
        ax.set_xlabel(f"{a} world [m]")
        ax.set_ylabel(f"{b} world [m]")
        ax.set_aspect("equal", adjustable="datalim")
        ax.grid(alpha=0.3)
        ax.set_title(f"{title} view", fontsize=10)
    axes[0].legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.12))
    value = f"{best.value:.4g}" if best else "no feasible optimum"
    fig.suptitle(f"{result.case.name}: {result.case.speed:g} m/s from {result.case.from_deg:g}°, "
                 f"{result.case.objective} nominal {result.nominal.objective(result.case.objective):.4g} -> "
                 f"best {value} (grey: nominal, red: best)", fontsize=11)
    fig.tight_layout()
    return save_figure(fig, path)


def plot_stance_sweep(path: str | Path, problem, rows) -> Path:
    """The current sweep: the objective, the friction usage and the tip-over margin of the nominal (dashed)
    and best (solid) stances against current speed, one colour per bearing."""
    spec = problem.sweep
    fig, axes = plt.subplots(1, 3, figsize=(15, 4.4))
    for k, f in enumerate(spec.from_deg):
        rs = [r for r in rows if abs(bearing_from(r.direction_deg) - f % 360.0) < 1e-9]
        v = [r.speed for r in rs]
        colour = _COLOURS[k % len(_COLOURS)]
        series = ((lambda r: r.nominal_value, lambda r: r.value),
                  (lambda r: r.nominal.friction_usage, lambda r: r.best.report.friction_usage if r.best else np.nan),
                  (lambda r: r.nominal.tipover_margin, lambda r: r.best.report.tipover_margin if r.best else np.nan))
        for ax, (nom, best) in zip(axes, series, strict=True):
            ax.plot(v, [nom(r) for r in rs], "--o", color=colour, ms=3, label=f"nominal, from {f:g}°")
            ax.plot(v, [best(r) for r in rs], "-s", color=colour, ms=3, label=f"best, from {f:g}°")
    unit = STANCE_UNITS[spec.objective]
    for ax, label in zip(axes, (f"{spec.objective}" + (f" [{unit}]" if unit else ""), "friction usage",
                                "tip-over margin [m]"), strict=True):
        ax.set_xlabel("current speed [m/s]")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=7)
    axes[1].axhline(1.0, color="black", lw=0.8)
    axes[2].axhline(0.0, color="black", lw=0.8)
    fig.suptitle(f"{problem.name}: stance optimised for {spec.objective} in a current", fontsize=11)
    fig.tight_layout()
    return save_figure(fig, path)


def plot_endurance(path: str | Path, problem, endurances) -> Path:
    """The strongest current per bearing: nominal against optimised stance, bars [m/s]."""
    fig, ax = plt.subplots(figsize=(7.5, 4.2))
    labels = [f"from {bearing_from(e.direction_deg):g}°" for e in endurances]
    x = np.arange(len(endurances))
    ax.bar(x - 0.2, [e.nominal_speed for e in endurances], 0.4, color="0.6", label="nominal stance")
    ax.bar(x + 0.2, [e.best_speed for e in endurances], 0.4, color="tab:red", label="optimised stance")
    for i, e in enumerate(endurances):
        ax.text(i + 0.2, e.best_speed, f"{e.best_speed:.2f}\n({e.limit})", ha="center", va="bottom", fontsize=7)
        ax.text(i - 0.2, e.nominal_speed, f"{e.nominal_speed:.2f}", ha="center", va="bottom", fontsize=7)
    ax.set_xticks(x, labels)
    ax.set_ylabel("strongest current it stands in [m/s]")
    ax.set_ylim(0, 1.25 * max(e.best_speed for e in endurances))
    ax.grid(alpha=0.3, axis="y")
    ax.legend(fontsize=8, loc="lower right")
    ax.set_title(f"{problem.name}: the current the robot endures (friction {problem.conditions.friction:g})",
                 fontsize=10)
    fig.tight_layout()
    return save_figure(fig, path)


def plot_stance_grid(path: str | Path, problem, result: SweepResult) -> Path:
    """A grid of standing stances: the quantity against one parameter (curve) or two (heat map; white where
    a foot cannot reach the seabed), with the nominal stance marked and the grid's best point."""
    spec = result.sweep
    speed, from_deg = spec.cases[0]
    unit = STANCE_UNITS[spec.quantity]
    label = spec.quantity + (f" [{unit}]" if unit else "")
    sign = -1.0 if spec.quantity == "tipover_margin" else 1.0
    fig, ax = plt.subplots(figsize=(7.4, 5.4))
    v = result.value
    if len(spec.axes) == 1:
        x = result.grids[0]
        ax.plot(x, v, "-o", ms=3, color="black")
        ax.axvline(spec.base[spec.axes[0].index], color="0.5", ls="--", label=f"nominal ({result.nominal_value:.3g})")
        if np.isfinite(v).any():
            k = int(np.nanargmin(sign * v))
            ax.plot(x[k], v[k], "*", color="white", mec="black", ms=14, label=f"best on the grid ({v[k]:.3g})")
        ax.set_xlabel(spec.axes[0].name)
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    else:
        a, b = result.grids
        da = a[1] - a[0] if len(a) > 1 else 1.0
        db = b[1] - b[0] if len(b) > 1 else 1.0
        extent = (a[0] - da / 2, a[-1] + da / 2, b[0] - db / 2, b[-1] + db / 2)
        im = ax.imshow(v.T, origin="lower", extent=extent, aspect="auto", cmap="viridis", interpolation="nearest")
        fig.colorbar(im, ax=ax, label=label)
        ax.plot(spec.base[spec.axes[0].index], spec.base[spec.axes[1].index], "o", color="white", mec="black",
                ms=8, label=f"nominal ({result.nominal_value:.3g})")
        if np.isfinite(v).any():
            k = np.unravel_index(np.nanargmin(sign * v), v.shape)
            ax.plot(a[k[0]], b[k[1]], "*", color="white", mec="black", ms=14, label=f"best on the grid ({v[k]:.3g})")
        ax.set_xlabel(spec.axes[0].name)
        ax.set_ylabel(spec.axes[1].name)
    ax.legend(fontsize=7, facecolor="0.85")
    ax.set_title(f"{spec.name}: {spec.quantity}, {speed:g} m/s from {from_deg:g}°"
                 + (f" ({result.unreachable} unreachable)" if result.unreachable else ""), fontsize=10)
    fig.tight_layout()
    return save_figure(fig, path)


# ---- the paper's SCARA (kind: postures) ------------------------------------------------------------------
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
    theta = ax0.values
    cases = sweep.cases
    fig, axes = plt.subplots(len(cases), 1, figsize=(7.0, 2.7 * len(cases) + 0.6), sharex=True, squeeze=False)
    for ci, (case, ax) in enumerate(zip(cases, axes[:, 0], strict=True)):
        ax.axhline(0.0, color="0.6", lw=0.8)
        for j, jn in enumerate(result.joints):
            colour = _JOINT_COLOURS[j % len(_JOINT_COLOURS)]
            ax.plot(theta, result.value[ci, j], color=colour, lw=1.6, label=f"$\\tau_{{{j + 1}}}$ ({jn})")
            for f in result.find(case.name, jn, "sign_change"):
                ax.plot(f.angle, 0.0, "o", mfc="white", mec=colour, ms=6, zorder=5)
            for f in result.find(case.name, jn, "min_abs"):
                if f.is_global and not f.at_zero:
                    y = np.interp(f.angle, theta, result.value[ci, j])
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
    if ax0.stop - ax0.start >= 180:
        last.set_xticks(np.arange(ax0.start, ax0.stop + 1e-9, 60.0))
    last.set_xlabel(f"angle of joint {ax0.name} [deg]")
    handles = [Line2D([], [], ls="", marker="o", mfc="white", mec="0.2", label="sign change"),
               Line2D([], [], ls="", marker="v", color="0.2", label="least |tau|")]
    if paper_marks:
        handles.append(Line2D([], [], color="0.35", ls=":", label="paper's angle"))
    fig.legend(handles=handles, loc="lower center", fontsize=8, ncol=len(handles), frameon=False)
    fig.suptitle(sweep.title, fontsize=11)
    fig.tight_layout(rect=(0, 0.025, 1, 1))
    return save_figure(fig, path)


def plot_map(path: str | Path, result: SweepResult, quantity: str,
             lines: Sequence[tuple[SliceCheck, SweepResult]] = ()) -> Path:
    """Heat maps of ``|tau|`` [N m, log scale] of the map's plotted joints for its plotted velocity case over
    the two swept angles [deg], with the zero line of ``tau`` of ``plot.zero_of`` (dashed), the 1-D sweeps
    that lie in the map (``lines``, from :func:`~crabster_plan.posture.scara.map_slices`) with their points of
    least ``|tau|``, and the map's own least ``|tau|`` (star)."""
    sweep = result.sweep
    spec = sweep.plot
    a0, a1 = sweep.axes
    x, y = a0.values, a1.values
    ci = result.case(spec.velocity)
    case = sweep.cases[ci]
    fig, axes = plt.subplots(1, len(spec.joints), figsize=(6.2 * len(spec.joints), 6.4), squeeze=False)
    # pixel edges: each grid angle is the centre of its pixel
    extent = (x[0] - a0.step / 2, x[-1] + a0.step / 2,
              y[0] - a1.step / 2, y[-1] + a1.step / 2)
    for ax, jn in zip(axes[0], spec.joints, strict=True):
        j = result.joints.index(jn)
        mag = np.abs(result.value[ci, j]).T  # rows = second axis (y)
        positive = mag[mag > 0]
        # Floor at 1e-3 of the peak: exact zeros would otherwise stretch the log scale over decades of
        # round-off.
        norm = LogNorm(vmin=max(positive.min(), 1e-3 * mag.max()), vmax=mag.max()) if positive.size else None
        im = ax.imshow(np.maximum(mag, norm.vmin if norm else 0.0), origin="lower", extent=extent,
                       aspect="equal", cmap="viridis", norm=norm, interpolation="nearest")
        fig.colorbar(im, ax=ax, shrink=0.82, label=f"|{quantity}_{jn}| [N m]")
        handles = []
        if spec.zero_of is not None:
            z = result.value[ci, result.joints.index(spec.zero_of)].T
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
            if case.name in [c.name for c in line.sweep.cases]:
                for f in line.find(case.name, jn, "min_abs"):
                    if f.is_global:
                        t = _wrap_into(f.angle, along.start - along.step / 2)
                        px, py = (t, s.fixed_deg) if s.varying == 0 else (s.fixed_deg, t)
                        ax.plot(px, py, "v", color=colour, mec="black", ms=8, zorder=6)
        for f in result.find(case.name, jn, "min_abs"):
            ax.plot(*f.angles_deg, "*", color="white", mec="black", ms=13, zorder=7)
            handles.append(Line2D([], [], ls="", marker="*", color="white", mec="black", ms=10,
                                  label=f"least |{quantity}_{jn}| on the map ({f.value:.3g})"))
        handles.append(Line2D([], [], ls="", marker="v", color="0.5", mec="black",
                              label="least |tau| along a sweep"))
        ax.set_xlabel(f"{a0.name} [deg]")
        ax.set_ylabel(f"{a1.name} [deg]")
        for axis, a, set_ticks in ((x, a0, ax.set_xticks), (y, a1, ax.set_yticks)):
            set_ticks(np.arange(a.start, a.stop + 1e-9, 60.0) if a.stop - a.start >= 180
                      else axis[::max(1, len(axis) // 6)])
        ax.set_xlim(extent[0], extent[1])
        ax.set_ylim(extent[2], extent[3])
        ax.set_title(f"|{quantity}_{jn}|, {case.label}", fontsize=10)
        # A grey legend box, so that the white zero line's entry shows.
        ax.legend(handles=handles, fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.11), ncol=2,
                  facecolor="0.72", framealpha=1.0)
    held = ", ".join(f"{jn} = {sweep.base[i] * 180 / np.pi:g}°" for i, jn in enumerate(result.joints)
                     if i not in (a0.index, a1.index))
    fig.suptitle(f"{sweep.title}" + (f" ({held})" if held else ""), fontsize=11)
    fig.tight_layout()
    return save_figure(fig, path)
