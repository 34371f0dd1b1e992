"""The campaign's summary figures, chosen by the shape of its parameters: a metric against one parameter, heat maps
over two (a polar map for a current's speed and bearing), scatter plots otherwise, and the Pareto front of two
metrics. They take the table's rows; they run nothing. Imported by the campaign's run only when it draws
(matplotlib, with the Agg backend of :mod:`crabster_plan.io.figures`)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from crabster_plan.campaign.kinds import KINDS, pareto_front
from crabster_plan.io.figures import plt  # pyplot on the Agg backend
from crabster_plan.io.figures import save_figure as _save


def _numeric(rows: list[dict], key: str) -> bool:
    return all(isinstance(r[key], int | float) and not isinstance(r[key], bool) for r in rows)


def summary_figures(c, rows: list[dict], out: Path) -> list[Path]:
    """Write the figures of the verified rows into ``out``; returns their paths."""
    ok = [r for r in rows if r["verified"]]
    axes = [a.name for a in c.axes]
    metrics = list(c.metrics)
    if not ok or not metrics:
        return []
    files = []
    num = [a for a in axes if _numeric(ok, a)]
    pair = next((p for p in c.parameters if p.form == "speed_bearing"), None)
    if pair is not None and len(axes) == 2 and c.sampling != "random":
        files.append(_polar_maps(c, ok, pair, metrics, out))
    elif len(num) == 2 and len(axes) == 2 and c.sampling == "grid":
        files.append(_heat_maps(c, ok, num, metrics, out))
    elif len(num) >= 1:
        files.append(_against_each(c, ok, num, metrics, out))
    if c.pareto:
        files.append(_pareto(c, ok, KINDS[c.kind].larger_is_better, out))
    return files


def _grid_values(ok: list[dict], key: str) -> list:
    return sorted({r[key] for r in ok})


def _heat_maps(c, ok, num, metrics, out: Path) -> Path:
    xs, ys = _grid_values(ok, num[0]), _grid_values(ok, num[1])
    fig, axs = plt.subplots(1, len(metrics), figsize=(4.6 * len(metrics), 4.0), squeeze=False)
    for ax, m in zip(axs[0], metrics, strict=True):
        Z = np.full((len(ys), len(xs)), np.nan)
        for r in ok:
            Z[ys.index(r[num[1]]), xs.index(r[num[0]])] = r[m]
        im = ax.imshow(Z, origin="lower", aspect="auto", cmap="viridis",
                       extent=(-0.5, len(xs) - 0.5, -0.5, len(ys) - 0.5))
        ax.set_xticks(range(len(xs)), [f"{v:g}" for v in xs])
        ax.set_yticks(range(len(ys)), [f"{v:g}" for v in ys])
        for i in range(len(ys)):
            for j in range(len(xs)):
                if np.isfinite(Z[i, j]):
                    ax.text(j, i, f"{Z[i, j]:.3g}", ha="center", va="center", fontsize=7, color="w")
        ax.set_xlabel(num[0])
        ax.set_ylabel(num[1])
        ax.set_title(m, fontsize=10)
        fig.colorbar(im, ax=ax, shrink=0.85)
    fig.suptitle(f"{c.name}: verified cases (blank: not verified)", fontsize=10)
    fig.tight_layout()
    return _save(fig, out / "heatmaps.png")


def _polar_maps(c, ok, pair, metrics, out: Path) -> Path:
    s_key, b_key = (a.name for a in pair.axes)
    speeds, bearings = _grid_values(ok, s_key), _grid_values(ok, b_key)
    fig = plt.figure(figsize=(4.8 * len(metrics), 4.4))
    for k, m in enumerate(metrics):
        ax = fig.add_subplot(1, len(metrics), k + 1, projection="polar")
        b = np.radians(bearings + [bearings[0] + 360.0])
        Z = np.full((len(speeds), len(b)), np.nan)
        for r in ok:
            i, j = speeds.index(r[s_key]), bearings.index(r[b_key])
            Z[i, j] = r[m]
        Z[:, -1] = Z[:, 0]
        for i, s in enumerate(speeds):
            if s == 0:  # one case whatever the bearing
                Z[i, :] = np.nanmean(Z[i, :]) if np.any(np.isfinite(Z[i, :])) else np.nan
        B, S = np.meshgrid(b, speeds)
        pc = ax.contourf(B, S, Z, levels=14, cmap="viridis") if np.isfinite(Z).sum() > 3 else None
        ax.scatter(B.ravel(), S.ravel(), s=6, c="k")
        ax.set_title(f"{m}\n(radius: current speed [m/s], angle: bearing)", fontsize=9)
        if pc is not None:
            fig.colorbar(pc, ax=ax, shrink=0.7, pad=0.1)
    fig.tight_layout()
    return _save(fig, out / "polar_maps.png")


def _against_each(c, ok, num, metrics, out: Path) -> Path:
    fig, axs = plt.subplots(len(metrics), len(num), figsize=(4.4 * len(num), 2.8 * len(metrics)), squeeze=False)
    for i, m in enumerate(metrics):
        for j, a in enumerate(num):
            ax = axs[i][j]
            pts = sorted((r[a], r[m]) for r in ok)
            x, y = (np.array(v, float) for v in zip(*pts, strict=True))
            ax.plot(x, y, "o-" if len(num) == 1 and c.sampling != "random" else "o", ms=4)
            ax.set_xlabel(a)
            ax.set_ylabel(m)
            ax.grid(alpha=0.3)
    fig.suptitle(f"{c.name}: verified cases", fontsize=10)
    fig.tight_layout()
    return _save(fig, out / "metrics.png")


def _pareto(c, ok, larger, out: Path) -> Path:
    a, b = c.pareto
    front = pareto_front(ok, (a, b), larger)
    fig, ax = plt.subplots(figsize=(5.6, 4.4))
    ax.scatter([r[a] for r in ok], [r[b] for r in ok], s=18, c="0.6", label="verified cases")
    ax.plot([r[a] for r in front], [r[b] for r in front], "o-", c="C3", ms=5, label="Pareto front")
    for r in front:
        ax.annotate(str(r["row"]), (r[a], r[b]), fontsize=7, xytext=(3, 3), textcoords="offset points")
    ax.set_xlabel(a + (" (larger is better)" if a in larger else ""))
    ax.set_ylabel(b + (" (larger is better)" if b in larger else ""))
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title(f"{c.name}: Pareto front (labels: table rows)", fontsize=10)
    fig.tight_layout()
    return _save(fig, out / "pareto.png")
