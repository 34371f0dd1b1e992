"""Figures of a walking gait from its :class:`~crabster_plan.gait.evaluation.GaitEvaluation` (and optionally the
baseline's, drawn for comparison): the gait diagram, foot forces and friction usage, body pose, joint torques and
power, postures, tip-over margin and clearance. Every figure is a PNG written atomically
(:func:`crabster_plan.io.figures.save_figure`).

Figures take results and never compute anything of the model (no import of :mod:`crabster_plan.model` here,
checked by ``tests/gait/test_plots.py``); the postures come as :class:`~crabster_plan.io.frames.Frames` from
:func:`crabster_plan.gait.frames.posture_frames`. Fixed margins (inches), not matplotlib's constrained layout,
which costs a large part of a figure's save time.
"""

from __future__ import annotations

import itertools
import textwrap
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np
from matplotlib.collections import LineCollection

from crabster_plan.gait.evaluation import GaitEvaluation
from crabster_plan.gait.schedule import leg_places
from crabster_plan.io.figures import JOINT_COLOURS, plt, save_figure
from crabster_plan.io.frames import Frames

GAIT_FIGURES = ("gait_diagram", "foot_forces", "body_pose", "torques", "postures", "tipover")
"""The figures :func:`gait_figures` draws, ``<name>.png`` each."""

LEG_COLOURS = ("tab:blue", "tab:orange", "tab:green", "tab:red", "tab:purple", "tab:brown", "tab:pink",
               "tab:olive")
STANCE_COLOUR = "0.25"
SEABED_COLOUR = "saddlebrown"
BASELINE = {"ls": "--", "lw": 1.0, "alpha": 0.8}
USAGE_AXIS = 2.2  # the friction usage axis stops here


def _margins(fig, left=0.9, right=0.25, top=0.75, bottom=0.55, **space) -> None:
    """Fixed margins [in] (the figure's size stays what it was made with)."""
    w, h = fig.get_size_inches()
    fig.subplots_adjust(left=left / w, right=1 - right / w, top=1 - top / h, bottom=bottom / h, **space)


def _head(title: str) -> str:
    return f"{title}: " if title else ""


# ---- the legs' order and styles -----------------------------------------------------------------------------
def leg_sides(ev: GaitEvaluation) -> tuple[list[int], list[int]]:
    """The left and right legs (indices into ``ev.legs``), each from the rear to the front, by each foot's mean
    place relative to the body in the heading frame over the cycle (the hips' places are not in the evaluation;
    a foot stays on its hip's side and in its order along the body)."""
    yaw = ev.pose[5]
    rel = ev.feet[0:2] - ev.pose[0:2, None, :]  # (2, L, K) [m, world]
    c, s = np.cos(yaw), np.sin(yaw)
    x = (c[None] * rel[0] + s[None] * rel[1]).mean(axis=1)
    y = (-s[None] * rel[0] + c[None] * rel[1]).mean(axis=1)
    return leg_places(list(zip(x.tolist(), y.tolist(), strict=True)))


def leg_order(ev: GaitEvaluation) -> list[int]:
    """Legs in reading order: the left side from the rear to the front, then the right side."""
    left, right = leg_sides(ev)
    return left + right


def _styles(ev: GaitEvaluation) -> dict[int, dict]:
    """A colour per leg (in :func:`leg_order`) and a line style per side: left solid, right dashed, so that
    mirrored legs whose curves coincide stay visible."""
    left, right = leg_sides(ev)
    out = {}
    for k, i in enumerate(left + right):
        out[i] = {"color": LEG_COLOURS[k % len(LEG_COLOURS)], "ls": "-" if i in left else "--", "lw": 1.4}
    return out


def stance_intervals(ev: GaitEvaluation, i: int) -> list[tuple[float, float]]:
    """Leg ``i``'s stance phases as ``(start, end)`` [s]: runs of grid intervals with the foot on the seabed at
    both ends (the stance rows include the touchdown and the lift-off samples)."""
    on = ev.stance[i]
    both = on[:-1] & on[1:]
    out: list[tuple[float, float]] = []
    for k in np.flatnonzero(both):
        a, b = float(ev.t[k]), float(ev.t[k + 1])
        if out and abs(out[-1][1] - a) < 1e-12:
            out[-1] = (out[-1][0], b)
        else:
            out.append((a, b))
    return out


def duty_factors(ev: GaitEvaluation) -> np.ndarray:
    """(L,) each leg's stance time over the period (from :func:`stance_intervals`)."""
    return np.array([sum(b - a for a, b in stance_intervals(ev, i)) for i in range(len(ev.legs))]) / ev.period


def _stance_only(ev: GaitEvaluation, x: np.ndarray) -> np.ndarray:
    return np.where(ev.stance, x, np.nan)


# ---- gait_diagram.png ---------------------------------------------------------------------------------------
def gait_diagram_figure(ev: GaitEvaluation, title: str = ""):
    """Stance (bars) and swing (blank) of every leg over one cycle, left side rear to front then right side, with
    each leg's duty factor, and the number of feet on the seabed below. Returns the figure (not saved)."""
    order = leg_order(ev)
    duty = duty_factors(ev)
    L = len(order)
    height = 0.42 * L + 2.6
    fig, (ax, cnt) = plt.subplots(2, 1, figsize=(10, height), sharex=True,
                                  gridspec_kw={"height_ratios": (0.42 * L, 1.0)})
    _margins(fig, left=1.5, right=1.1, top=0.8, bottom=0.6, hspace=0.12)
    styles = _styles(ev)
    for row, i in enumerate(order):
        y = L - 1 - row
        spans = [(a, b - a) for a, b in stance_intervals(ev, i)]
        ax.broken_barh(spans, (y - 0.35, 0.7), facecolors=styles[i]["color"], edgecolor="k", lw=0.6)
        ax.text(1.01, y, f"duty {duty[i]:.2f}", transform=ax.get_yaxis_transform(), va="center", fontsize=8)
    ax.set_yticks(range(L))
    ax.set_yticklabels([ev.legs[i] for i in reversed(order)], fontsize=8)
    ax.set_ylim(-0.6, L - 0.4)
    ax.set_xlim(ev.t[0], ev.t[-1])
    ax.grid(alpha=0.3, axis="x")
    ax.set_title("bars: foot on the seabed (stance); blank: swing. Left side rear to front, then right side",
                 fontsize=8, loc="left")
    count = ev.stance.sum(axis=0)
    cnt.step(ev.t, count, where="mid", color="k", lw=1.3)
    cnt.set_ylim(-0.3, L + 0.3)
    cnt.set_ylabel("feet on\nthe seabed", fontsize=8)
    cnt.set_xlabel("time in the cycle [s]")
    cnt.grid(alpha=0.3)
    fig.suptitle(f"{_head(title)}gait diagram, period {ev.period:.3g} s, stride {ev.stride:.3g} m "
                 f"({ev.speed:.3g} m/s)", fontsize=11)
    return fig


# ---- foot_forces.png ----------------------------------------------------------------------------------------
def foot_forces_figure(ev: GaitEvaluation, baseline: GaitEvaluation | None = None, title: str = ""):
    """Normal force [N] of each foot and its friction usage ``|f_xy| / (mu f_z)`` with the limit 1, stance only
    (the peak per foot in the legend); the baseline's, if given, thin dotted in the same colours. Returns the
    figure (not saved)."""
    fig, axes = plt.subplots(2, 1, figsize=(10, 7.2), sharex=True)
    _margins(fig, left=0.9, right=2.6, top=0.75, bottom=0.6, hspace=0.15)
    styles = _styles(ev)
    nf, usage = _stance_only(ev, ev.normal_force), _stance_only(ev, ev.friction_usage)
    for i in leg_order(ev):
        nm = ev.legs[i]
        axes[0].plot(ev.t, nf[i], label=f"{nm} (peak {np.nanmax(nf[i], initial=0):.0f} N)", **styles[i])
        axes[1].plot(ev.t, usage[i], label=f"{nm} (peak {np.nanmax(usage[i], initial=0):.2f})", **styles[i])
        if baseline is not None and nm in baseline.legs:
            j = baseline.legs.index(nm)
            for ax, x in ((axes[0], baseline.normal_force), (axes[1], baseline.friction_usage)):
                ax.plot(baseline.t, np.where(baseline.stance[j], x[j], np.nan), color=styles[i]["color"], ls=":",
                        lw=0.9)
    axes[1].axhline(1.0, color="r", ls="--", lw=1.2, label="limit: the foot slides")
    if baseline is not None:
        axes[1].plot([], [], color="0.4", ls=":", lw=0.9, label="baseline (dotted)")
    axes[0].set_ylabel("normal force f_z [N]")
    axes[1].set_ylabel("friction usage |f_xy| / (mu f_z)")
    top = float(np.nanmax(usage, initial=0.0))
    # a foot touching down or lifting off carries almost no normal force, so its usage may spike: the axis stops
    # at twice the limit, and the legend gives every foot's peak
    axes[1].set_ylim(0, min(max(1.1, 1.1 * top), USAGE_AXIS))
    if top > USAGE_AXIS:
        axes[1].set_title(f"peaks above {USAGE_AXIS:g} off the axis (the legend gives each foot's peak)", fontsize=8,
                          loc="left")
    axes[1].set_xlabel("time in the cycle [s]")
    axes[1].set_xlim(ev.t[0], ev.t[-1])
    axes[0].set_title("the seabed's force on each stance foot (swing: no line); left legs solid, right dashed",
                      fontsize=8, loc="left")
    for ax in axes:
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0), frameon=False)
    fig.suptitle(f"{_head(title)}foot forces and friction usage (exact model), peak usage {top:.2f}", fontsize=11)
    return fig


# ---- body_pose.png ------------------------------------------------------------------------------------------
def body_pose_figure(ev: GaitEvaluation, baseline: GaitEvaluation | None = None, title: str = ""):
    """Body height [m], roll, pitch, yaw [deg], the advance along the heading minus ``speed t`` and the sideways
    drift [mm], and the magnitude of the body's Newton-Euler residual (force [N], moment [N m]); the baseline's
    dashed. Returns the figure (not saved)."""
    fig, axes = plt.subplots(4, 1, figsize=(10, 9.0), sharex=True, gridspec_kw={"height_ratios": (1, 1, 1, 0.6)})
    _margins(fig, left=1.0, right=2.4, top=0.75, bottom=0.6, hspace=0.18)
    runs = [(ev, {"lw": 1.5}, "")] + ([(baseline, BASELINE, " (baseline)")] if baseline is not None else [])
    for g, style, tag in runs:
        axes[0].plot(g.t, g.pose[2], color="k", label=f"height z{tag}", **style)
        for j, nm in enumerate(("roll", "pitch", "yaw")):
            axes[1].plot(g.t, np.degrees(g.pose[3 + j]), color=JOINT_COLOURS[j], label=f"{nm}{tag}", **style)
        d = np.asarray(g.direction, float)
        side = np.cross([0.0, 0.0, 1.0], d)
        moved = g.pose[0:3] - g.pose[0:3, :1]
        axes[2].plot(g.t, 1e3 * (d @ moved - g.speed * g.t), color="C0", label=f"advance - speed t{tag}", **style)
        axes[2].plot(g.t, 1e3 * (side @ moved), color="C1", label=f"sideways (left +){tag}", **style)
    res_f = np.linalg.norm(ev.body_residual[0:3], axis=0)
    res_m = np.linalg.norm(ev.body_residual[3:6], axis=0)
    axes[3].plot(ev.t, res_f, color="C3", lw=1.3, label=f"|force| [N] (max {res_f.max():.3g})")
    axes[3].plot(ev.t, res_m, color="C4", lw=1.3, ls="--", label=f"|moment| [N m] (max {res_m.max():.3g})")
    axes[0].set_ylabel("body height\nabove the seabed [m]")
    axes[1].set_ylabel("attitude [deg]")
    axes[2].set_ylabel("position [mm]")
    axes[3].set_ylabel("Newton-Euler\nresidual", fontsize=8)
    axes[2].set_title(f"along the heading ({', '.join(f'{c:.3g}' for c in ev.direction)}): advance minus the "
                      f"mean speed {ev.speed:.3g} m/s times t; sideways: to the left of the heading", fontsize=8,
                      loc="left")
    axes[3].set_xlabel("time in the cycle [s]")
    axes[3].set_xlim(ev.t[0], ev.t[-1])
    for ax in axes:
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0), frameon=False)
    fig.suptitle(f"{_head(title)}body pose over one cycle (world frame; R = Rz(yaw) Ry(pitch) Rx(roll))",
                 fontsize=11)
    return fig


# ---- torques.png --------------------------------------------------------------------------------------------
def _joint_labels(ev: GaitEvaluation, names: Mapping[str, Sequence[str]] | None, leg: str) -> list[str]:
    n = ev.tau[leg].shape[0]
    given = None if names is None else names.get(leg)
    return list(given) if given is not None and len(given) == n else [f"joint {j + 1}" for j in range(n)]


def torques_figure(ev: GaitEvaluation, baseline: GaitEvaluation | None = None, title: str = "",
                   joint_names: Mapping[str, Sequence[str]] | None = None):
    """Per leg (left column the left side, right column the right side, front at the top) every joint's torque
    ratio ``|tau| / limit`` with the limit 1 and the peak per joint written; below, the electrical power of each
    leg and of all legs [W] (the baseline's total dashed). The title gives the cost of transport (and the
    baseline's). ``joint_names``: per leg the joints' names (default ``joint 1..n``). Returns the figure."""
    left, right = leg_sides(ev)
    rows = max(len(left), len(right), 1)
    height = 2.0 * rows + 3.6
    fig = plt.figure(figsize=(12, height))
    grid = fig.add_gridspec(rows + 1, 2, height_ratios=[1.0] * rows + [1.35])
    _margins(fig, left=0.8, right=2.3, top=0.95, bottom=0.55, hspace=0.65, wspace=0.18)
    peak_all = max((float(np.max(r)) for r in ev.torque_ratio.values() if r.size), default=0.0)
    top = max(1.1, 1.08 * peak_all)
    first = None
    for col, side in enumerate((left, right)):
        for r, i in enumerate(reversed(side)):  # front leg at the top
            ax = fig.add_subplot(grid[r, col], sharex=first)
            first = first or ax
            nm = ev.legs[i]
            labels = _joint_labels(ev, joint_names, nm)
            ratio = ev.torque_ratio[nm]
            for j, lab in enumerate(labels):
                ax.plot(ev.t, ratio[j], color=JOINT_COLOURS[j % len(JOINT_COLOURS)], lw=1.2, label=lab)
            ax.axhline(1.0, color="r", ls="--", lw=1.0)
            ax.set_ylim(0, top)
            peaks = ", ".join(f"{lab} {ratio[j].max():.2f}" for j, lab in enumerate(labels))
            ax.set_title(textwrap.fill(f"{nm}: peak |tau|/limit {peaks}", 95), fontsize=7, loc="left")
            ax.grid(alpha=0.3)
            ax.tick_params(labelsize=7, labelbottom=False)
            if col == 0:
                ax.set_ylabel("|tau| / limit", fontsize=8)
            if col == 1 or not right:
                ax.legend(fontsize=6.5, loc="upper left", bbox_to_anchor=(1.01, 1.0), frameon=False)
    pw = fig.add_subplot(grid[rows, :], sharex=first)
    styles = _styles(ev)
    for i in leg_order(ev):
        nm = ev.legs[i]
        pw.plot(ev.t, ev.power[nm], label=f"{nm} (mean {ev.mean(ev.power[nm]):.0f} W)", **styles[i])
    pw.plot(ev.t, ev.electrical_power, color="k", lw=2.0, label=f"all legs (mean {ev.mean(ev.electrical_power):.0f} W)")
    cot = f"cost of transport {ev.cost_of_transport:.4g} J/m"
    if baseline is not None:
        pw.plot(baseline.t, baseline.electrical_power, color="k", ls="--", lw=1.3,
                label=f"baseline, all legs (mean {baseline.mean(baseline.electrical_power):.0f} W)")
        cot += f" (baseline {baseline.cost_of_transport:.4g} J/m)"
    pw.axhline(0.0, color="k", lw=0.5)
    pw.set_xlim(ev.t[0], ev.t[-1])
    pw.set_ylabel("electrical power [W]")
    pw.set_xlabel("time in the cycle [s]")
    pw.grid(alpha=0.3)
    pw.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0), frameon=False)
    fig.suptitle(f"{_head(title)}joint torques against their limits and electrical power (exact model)\n{cot}, "
                 f"peak torque ratio {peak_all:.2f}", fontsize=11)
    return fig


# ---- postures.png -------------------------------------------------------------------------------------------
_CORNERS = np.array(list(itertools.product((-0.5, 0.5), repeat=3)))  # unit box, corner bits x, y, z
_EDGES = [(a, b) for a, b in itertools.combinations(range(8), 2) if bin(a ^ b).count("1") == 1]


def postures_figure(ev: GaitEvaluation, frames: Frames, title: str = ""):
    """Top (world x-y, above) and side (world x-z, below) views of the whole robot at each of ``frames``'
    instants (:func:`crabster_plan.gait.frames.posture_frames`): each leg's stick, the body's box, the seabed;
    a foot on the seabed is a filled triangle, a foot in swing a hollow circle. Each panel is centred on the body
    and all share one scale. Returns the figure (not saved)."""
    idx = np.abs(ev.t[None, :] - frames.t[:, None]).argmin(axis=1)  # the frames are samples of ev
    count = frames.count
    chains = [frames.to_world(leg.chain) for leg in frames.legs]  # (M, n+1, 3) [m, world]
    segs = [frames.to_world(leg.segments) for leg in frames.legs]
    box = frames.to_world(np.repeat((_CORNERS * np.asarray(frames.body_size))[None], count, axis=0))
    rel = np.concatenate([c - frames.body_position[:, None, :] for c in chains] +
                         [box - frames.body_position[:, None, :]], axis=1)
    half = np.abs(rel[:, :, 0:2]).max(axis=(0, 1)) + 0.15  # x and y half-spans [m]
    zmax = float(max(np.max(np.concatenate(chains, axis=1)[:, :, 2]), np.max(box[:, :, 2]))) + 0.15
    width = 2.0 * count
    panel = (width - 1.3) / count
    height = panel * (2 * half[1] + zmax + 0.15) / (2 * half[0]) + 1.6
    fig, axes = plt.subplots(2, count, figsize=(width, height), squeeze=False,
                             gridspec_kw={"height_ratios": (2 * half[1], zmax + 0.15)})
    _margins(fig, left=0.8, right=0.2, top=0.8, bottom=0.5, wspace=0.08, hspace=0.12)
    names = [leg.name for leg in frames.legs]
    colour = {nm: LEG_COLOURS[k % len(LEG_COLOURS)] for k, nm in enumerate(ev.legs[i] for i in leg_order(ev))}
    for c in range(count):
        top, side = axes[0, c], axes[1, c]
        p = frames.body_position[c]
        for ax, (u, v) in ((top, (0, 1)), (side, (0, 2))):
            # one collection per kind of line: a figure of eight instants holds some 900 lines otherwise
            ax.add_collection(LineCollection([box[c, [a, b]][:, [u, v]] for a, b in _EDGES], colors="0.55",
                                             linewidths=0.8))
            sticks, colours, chain_lines = [], [], []
            for li, nm in enumerate(names):
                for s in segs[li][c]:
                    sticks.append(s[:, [u, v]])
                    colours.append(colour.get(nm, "k"))
                chain_lines.append(chains[li][c][:, [u, v]])
            ax.add_collection(LineCollection(sticks, colors=colours, linewidths=2.2, capstyle="round"))
            ax.add_collection(LineCollection(chain_lines, colors="0.15", linewidths=0.5))
        for nm in names:
            col = colour.get(nm, "k")
            k = ev.legs.index(nm)
            foot = ev.feet[:, k, idx[c]]
            on = bool(ev.stance[k, idx[c]])
            mark = {"marker": "^", "color": col, "mec": "k", "ms": 6} if on else \
                {"marker": "o", "mfc": "white", "mec": col, "ms": 5}
            top.plot([foot[0]], [foot[1]], ls="none", **mark)
            side.plot([foot[0]], [foot[2]], ls="none", **mark)
        side.axhline(0.0, color=SEABED_COLOUR, lw=2)
        top.set_xlim(p[0] - half[0], p[0] + half[0])
        top.set_ylim(p[1] - half[1], p[1] + half[1])
        side.set_xlim(p[0] - half[0], p[0] + half[0])
        side.set_ylim(-0.15, zmax)
        top.set_title(f"t = {frames.t[c]:.2f} s", fontsize=9)
        for ax in (top, side):
            ax.set_aspect("equal", adjustable="box")
            ax.grid(alpha=0.3)
            ax.tick_params(labelsize=6)
            if c > 0:
                ax.tick_params(labelleft=False)
        side.set_xlabel("x world [m]", fontsize=7)
    axes[0, 0].set_ylabel("y world [m] (top view)", fontsize=8)
    axes[1, 0].set_ylabel("z world [m] (side view)", fontsize=8)
    fig.suptitle(f"{_head(title)}postures over one cycle (world frame, each view centred on the body); "
                 "\u25b2 foot on the seabed, \u25cb foot in swing", fontsize=10)
    return fig


# ---- tipover.png --------------------------------------------------------------------------------------------
def tipover_figure(ev: GaitEvaluation, baseline: GaitEvaluation | None = None, title: str = ""):
    """The tip-over margin [m] (the centre of pressure's signed distance inside the support polygon; 0 tips) and
    each leg's clearance [m] (its lowest point above the seabed other than a stance foot) with the lowest over
    all legs bold; the baseline's dashed. Returns the figure (not saved)."""
    fig, axes = plt.subplots(2, 1, figsize=(10, 6.6), sharex=True)
    _margins(fig, left=0.9, right=2.6, top=0.75, bottom=0.6, hspace=0.15)
    k = int(np.nanargmin(ev.tipover_margin))
    axes[0].plot(ev.t, ev.tipover_margin, color="k", lw=1.6, label=f"least {ev.tipover_margin[k]:.3g} m "
                 f"at {ev.t[k]:.2f} s")
    if baseline is not None:
        axes[0].plot(baseline.t, baseline.tipover_margin, color="k", label=f"baseline (least "
                     f"{np.nanmin(baseline.tipover_margin):.3g} m)", **BASELINE)
    axes[0].axhline(0.0, color="r", ls="--", lw=1.2, label="0: the robot tips")
    axes[0].set_ylabel("tip-over margin [m]")
    axes[0].set_ylim(bottom=min(-0.05, float(np.nanmin(ev.tipover_margin)) - 0.05))
    styles = _styles(ev)
    for i in leg_order(ev):
        axes[1].plot(ev.t, ev.clearance[i], label=f"{ev.legs[i]} (least {ev.clearance[i].min():.3g} m)",
                     **{**styles[i], "lw": 1.0})
    low = ev.clearance.min(axis=0)
    m = int(np.argmin(low))
    axes[1].plot(ev.t, low, color="k", lw=2.2, label=f"lowest of all legs ({low[m]:.3g} m at {ev.t[m]:.2f} s)")
    if baseline is not None:
        axes[1].plot(baseline.t, baseline.clearance.min(axis=0), color="k",
                     label=f"baseline, lowest ({baseline.clearance.min():.3g} m)", **BASELINE)
    axes[1].axhline(0.0, color=SEABED_COLOUR, lw=2, label="seabed")
    axes[1].set_ylabel("clearance above the seabed [m]")
    axes[1].set_xlabel("time in the cycle [s]")
    axes[1].set_xlim(ev.t[0], ev.t[-1])
    axes[0].set_title("distance of the centre of pressure from the support polygon's edges (positive inside)",
                      fontsize=8, loc="left")
    axes[1].set_title("each leg's lowest point other than a stance foot", fontsize=8, loc="left")
    for ax in axes:
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0), frameon=False)
    fig.suptitle(f"{_head(title)}tip-over margin and clearance over one cycle (exact model)", fontsize=11)
    return fig


# ---- all of them --------------------------------------------------------------------------------------------
def gait_figures(out_dir: str | Path, ev: GaitEvaluation, baseline: GaitEvaluation | None = None, title: str = "",
                 postures: Frames | None = None, joint_names: Mapping[str, Sequence[str]] | None = None,
                 only: Sequence[str] = GAIT_FIGURES) -> list[Path]:
    """Write the figures of :data:`GAIT_FIGURES` named in ``only`` into ``out_dir`` (``<name>.png``), the baseline
    drawn for comparison where given; ``postures.png`` needs the sticks ``postures``
    (:func:`crabster_plan.gait.frames.posture_frames`) and is left out without them. ``title`` names the problem.
    Returns the paths written."""
    unknown = [nm for nm in only if nm not in GAIT_FIGURES]
    if unknown:
        raise ValueError(f"unknown gait figure(s) {', '.join(unknown)}; expected some of {', '.join(GAIT_FIGURES)}")
    out = Path(out_dir)
    draw = {"gait_diagram": lambda: gait_diagram_figure(ev, title),
            "foot_forces": lambda: foot_forces_figure(ev, baseline, title),
            "body_pose": lambda: body_pose_figure(ev, baseline, title),
            "torques": lambda: torques_figure(ev, baseline, title, joint_names),
            "postures": lambda: postures_figure(ev, postures, title),
            "tipover": lambda: tipover_figure(ev, baseline, title)}
    paths = []
    for nm in GAIT_FIGURES:
        if nm in only and (nm != "postures" or postures is not None):
            paths.append(save_figure(draw[nm](), out / f"{nm}.png"))
    return paths
