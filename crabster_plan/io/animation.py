"""Animations of :class:`~crabster_plan.io.frames.Frames`: a 3-D stick view (matplotlib ``mplot3d``) written as a
GIF (Pillow) or an MP4 (ffmpeg, where installed), atomically.

What is drawn per frame, in the world frame [m]: each leg's segments (thick, one colour per leg) over the chain of
its frame origins (thin), the foot; the body's box (dashed when the robot has no body block: only a marker of the
body origin); the seabed plane; the net hydrodynamic force on each leg as an arrow from the middle of the leg,
one scale for the whole animation (the legend gives it in N per metre of arrow); the current (world frame) as an
arrow with its speed, or "still water"; the body's velocity when it moves; a time stamp. The axes limits are
fixed over the animation and equal in scale, so that lengths read alike along x, y and z.

Drawing only: every number comes from the frames (the model's outputs); this module computes geometry for the
picture (arrow heads, box edges, limits, the arrow scale) and nothing of the model.

Deterministic: the same frames give the same GIF bytes (Agg renders the same pixels; Pillow's palette and the
GIF's frame duration and loop count are functions of them; nothing of the date or the machine is written).
"""

from __future__ import annotations

import io
import math
import shutil
from collections.abc import Callable
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib import animation  # noqa: E402
from matplotlib.lines import Line2D  # noqa: E402
from mpl_toolkits.mplot3d.art3d import Line3DCollection, Poly3DCollection  # noqa: E402
from PIL import Image  # noqa: E402

from crabster_plan.io.atomic import write_atomic  # noqa: E402
from crabster_plan.io.frames import Frames  # noqa: E402

FORMATS = (".gif", ".mp4")
SIZE_IN = (6.4, 4.8)  # figure size [in]
DPI = 100  # 640 x 480 pixels
VIEW = (22.0, -58.0)  # elevation, azimuth [deg]: from above and to the side, legs and seabed both visible
LEG_COLOURS = ("tab:blue", "tab:orange", "tab:green", "tab:purple", "tab:brown", "tab:pink", "tab:olive",
               "tab:cyan")
FORCE_COLOUR = "firebrick"
CURRENT_COLOUR = "navy"
BODY_COLOUR = "0.35"
VELOCITY_COLOUR = "black"
PALETTE_SAMPLES = 8  # frames the GIF's one palette is made from
MIN_SIDE = (0.7, 0.3)  # the x and y sides, and the z side, of the drawn box at least this fraction of its longest
ARROW_FRACTION = 0.3  # the longest force arrow, as a fraction of the scene's largest extent
_BOX_EDGES = ((0, 1), (1, 3), (3, 2), (2, 0), (4, 5), (5, 7), (7, 6), (6, 4), (0, 4), (1, 5), (2, 6), (3, 7))


def ffmpeg_binary() -> str | None:
    """The ffmpeg that encodes MP4: matplotlib's ``animation.ffmpeg_path`` where it is on the PATH, else the
    binary the ``imageio-ffmpeg`` package ships (``pip install imageio-ffmpeg``: an encoder without a system
    install; a test extra, so the MP4 path is tested), else None."""
    found = shutil.which(matplotlib.rcParams["animation.ffmpeg_path"])
    if found is not None:
        return found
    try:
        import imageio_ffmpeg  # optional: only where no system ffmpeg is found
    except ImportError:
        return None
    try:
        return imageio_ffmpeg.get_ffmpeg_exe()
    except RuntimeError:  # the package without a binary for this platform
        return None


def ffmpeg_available() -> bool:
    """Whether an MP4 encoder is found (:func:`ffmpeg_binary`)."""
    return ffmpeg_binary() is not None


def nice_ceil(x: float) -> float:
    """The smallest of 1, 2, 5 x 10^k at least ``x`` (> 0)."""
    k = math.floor(math.log10(x))
    for m in (1.0, 2.0, 5.0, 10.0):
        if m * 10.0**k >= x * (1 - 1e-12):
            return m * 10.0**k
    return 10.0 ** (k + 1)


def box_corners(size) -> np.ndarray:
    """(8, 3) corners of a box of ``size`` [m] centred on the origin; corner ``i`` has bit 2, 1, 0 of ``i`` for
    the sign of x, y, z."""
    h = 0.5 * np.asarray(size, float)
    return np.array([[(-1) ** (1 - (i >> 2 & 1)) * h[0], (-1) ** (1 - (i >> 1 & 1)) * h[1],
                      (-1) ** (1 - (i & 1)) * h[2]] for i in range(8)])


def arrow_segments(start: np.ndarray, vec: np.ndarray) -> list[np.ndarray]:
    """A 3-D arrow as three line segments (shaft and two head strokes, in a plane holding the world z axis where
    the arrow is not vertical); none for a zero vector."""
    up = np.array([0.0, 0.0, 1.0])
    L = float(np.linalg.norm(vec))
    if L < 1e-12:
        return []
    e = vec / L
    side = np.cross(e, up)
    if np.linalg.norm(side) < 1e-6:
        side = np.cross(e, np.array([1.0, 0.0, 0.0]))
    side /= np.linalg.norm(side)
    tip = start + vec
    h = 0.25 * L
    return [np.array([start, tip]), np.array([tip, tip - h * e + 0.5 * h * side]),
            np.array([tip, tip - h * e - 0.5 * h * side])]


class SharedPaletteGif(animation.PillowWriter):
    """matplotlib's Pillow GIF writer with one palette for every frame (median cut of a few frames, no
    dithering): a pixel that does not change keeps its index, so Pillow stores each frame as its change from the
    previous one. With a palette per frame (PillowWriter's own) the anti-aliased edges get new indices in every
    frame: the four-leg hover stroke's 40 frames take 897 KB instead of 231 KB."""

    def setup(self, fig, outfile, dpi=None) -> None:
        super().setup(fig, outfile, dpi=dpi)
        self._images: list[Image.Image] = []

    def grab_frame(self, **savefig_kwargs) -> None:
        buf = io.BytesIO()
        self.fig.savefig(buf, **{**savefig_kwargs, "format": "rgba", "dpi": self.dpi})
        self._images.append(Image.frombuffer("RGBA", self.frame_size, buf.getbuffer(), "raw", "RGBA", 0, 1)
                            .convert("RGB"))

    def finish(self) -> None:
        ims = self._images
        picks = sorted({round(i * (len(ims) - 1) / max(PALETTE_SAMPLES - 1, 1)) for i in range(PALETTE_SAMPLES)})
        w, h = ims[0].size
        montage = Image.new("RGB", (w, h * len(picks)))
        for j, i in enumerate(picks):
            montage.paste(ims[i], (0, j * h))
        palette = montage.quantize(colors=256, method=Image.Quantize.MEDIANCUT, dither=Image.Dither.NONE)
        frames = [im.quantize(palette=palette, dither=Image.Dither.NONE) for im in ims]
        frames[0].save(self.outfile, format="GIF", save_all=True, append_images=frames[1:],
                       duration=round(1000 / self.fps), loop=0)


class _Scene:
    """The world-frame geometry of every frame, the fixed limits and the force scale."""

    def __init__(self, frames: Frames) -> None:
        fr = frames
        self.chains = [fr.to_world(leg.chain) for leg in fr.legs]  # (K, n+1, 3)
        self.segments = [fr.to_world(leg.segments) for leg in fr.legs]  # (K, S, 2, 3)
        self.force_points = [fr.to_world(leg.force_point[:, None, :])[:, 0] for leg in fr.legs]
        forces = [fr.vectors_to_world(leg.force) for leg in fr.legs]
        self.box = fr.to_world(np.repeat(box_corners(fr.body_size)[None], fr.count, axis=0))  # (K, 8, 3)
        geometry = np.concatenate([c.reshape(-1, 3) for c in self.chains]
                                  + [s.reshape(-1, 3) for s in self.segments] + [self.box.reshape(-1, 3)])
        extent = float(np.max(np.ptp(geometry, axis=0)))
        fmax = max((float(np.max(np.linalg.norm(f, axis=1))) for f in forces), default=0.0)
        # newtons per metre of arrow: a round number, so that the legend reads exactly
        self.n_per_m = nice_ceil(fmax / (ARROW_FRACTION * extent)) if fmax > 0 else 1.0
        self.forces = [f / self.n_per_m for f in forces]  # [m] arrow vectors
        tips = np.concatenate([(p + f) for p, f in zip(self.force_points, self.forces, strict=True)]) \
            if fr.legs else np.zeros((0, 3))
        pts = np.concatenate([geometry, tips])
        lo, hi = pts.min(axis=0), pts.max(axis=0)
        if fr.seabed is not None:  # the seabed's height over the scene's x-y range
            zs = self.seabed_z(fr.seabed, np.array([lo[0], hi[0]]), np.array([lo[1], hi[1]]))
            lo[2], hi[2] = min(lo[2], np.min(zs)), max(hi[2], np.max(zs))
        pad = 0.06 * max(float(np.max(hi - lo)), 1e-3)
        lo, hi = lo - pad, hi + pad
        # a scene much taller than wide (or flat) leaves the box's projection too narrow (or overflowing the
        # figure): widen the short sides about their middle
        span = float(np.max(hi - lo))
        least = np.array([MIN_SIDE[0], MIN_SIDE[0], MIN_SIDE[1]]) * span
        grow = np.maximum(least - (hi - lo), 0.0)
        self.lo, self.hi = lo - grow / 2, hi + grow / 2
        self.extent = float(np.max(self.hi - self.lo))

    @staticmethod
    def seabed_z(seabed, xs: np.ndarray, ys: np.ndarray) -> np.ndarray:
        """Heights of the seabed plane over the grid ``xs`` x ``ys`` (plane through ``p`` with normal ``n``)."""
        p, n = (np.asarray(v, float) for v in seabed)
        X, Y = np.meshgrid(xs, ys)
        nz = n[2] if abs(n[2]) > 1e-9 else 1e-9
        return p[2] - (n[0] * (X - p[0]) + n[1] * (Y - p[1])) / nz


def _draw(frames: Frames, scene: _Scene):
    """The figure and a function that sets it to frame ``k``."""
    fr, sc = frames, scene
    fig = plt.figure(figsize=SIZE_IN, dpi=DPI)
    ax = fig.add_axes((0.0, 0.0, 1.0, 0.9), projection="3d")
    ax.view_init(*VIEW)
    ax.set_proj_type("ortho")  # lengths compare alike across the picture (no perspective)
    ax.set_xlim(sc.lo[0], sc.hi[0])
    ax.set_ylim(sc.lo[1], sc.hi[1])
    ax.set_zlim(sc.lo[2], sc.hi[2])
    ax.set_box_aspect(tuple(sc.hi - sc.lo), zoom=0.95)  # equal scale along x, y and z
    ax.set_xlabel("x world [m]", fontsize=7, labelpad=-4)
    ax.set_ylabel("y world [m]", fontsize=7, labelpad=-4)
    ax.set_zlabel("z world [m]", fontsize=7, labelpad=-4)
    ax.tick_params(labelsize=6, pad=-2)
    fig.suptitle(fr.title, fontsize=11, y=0.985)
    fig.text(0.5, 0.905, fr.subtitle, ha="center", fontsize=8)

    if fr.seabed is not None:
        xs, ys = np.array([sc.lo[0], sc.hi[0]]), np.array([sc.lo[1], sc.hi[1]])
        Z = sc.seabed_z(fr.seabed, xs, ys)
        quad = [(xs[0], ys[0], Z[0, 0]), (xs[1], ys[0], Z[0, 1]), (xs[1], ys[1], Z[1, 1]), (xs[0], ys[1], Z[1, 0])]
        ax.add_collection3d(Poly3DCollection([quad], facecolor="tan", edgecolor="saddlebrown", alpha=0.35, lw=0.8),
                            autolim=False)

    body = Line3DCollection([], colors=BODY_COLOUR, linewidths=1.0, linestyles="-" if fr.body_given else "--")
    ax.add_collection3d(body, autolim=False)
    chains, segs, feet = [], [], []
    for i, _leg in enumerate(fr.legs):
        colour = LEG_COLOURS[i % len(LEG_COLOURS)]
        chains.append(ax.plot([], [], [], color="0.15", lw=0.7)[0])
        s = Line3DCollection([], colors=colour, linewidths=3.0)
        ax.add_collection3d(s, autolim=False)
        segs.append(s)
        feet.append(ax.plot([], [], [], "o", color=colour, ms=3)[0])
    arrows = Line3DCollection([], colors=FORCE_COLOUR, linewidths=1.6)
    ax.add_collection3d(arrows, autolim=False)
    moving = Line3DCollection([], colors=VELOCITY_COLOUR, linewidths=1.4)
    ax.add_collection3d(moving, autolim=False)

    speed = float(np.linalg.norm(fr.current))
    if speed > 0:
        start = np.array([sc.lo[0], sc.hi[1], sc.hi[2]]) + 0.08 * sc.extent * np.array([1.0, -1.0, -1.0])
        vec = 0.22 * sc.extent * fr.current / speed
        ax.add_collection3d(Line3DCollection(arrow_segments(start, vec), colors=CURRENT_COLOUR, linewidths=2.0),
                            autolim=False)
        current_label = f"current {speed:.3g} m/s (world)"
    else:
        current_label = "still water (no current)"

    handles = [Line2D([], [], color=LEG_COLOURS[i % len(LEG_COLOURS)], lw=3, label=f"leg {leg.name}")
               for i, leg in enumerate(fr.legs)]
    handles += [Line2D([], [], color=FORCE_COLOUR, lw=1.6,
                       label=f"net fluid force on a leg, 1 m = {sc.n_per_m:g} N"),
                Line2D([], [], color=CURRENT_COLOUR if speed > 0 else "none", lw=2, label=current_label),
                Line2D([], [], color=BODY_COLOUR, lw=1, ls="-" if fr.body_given else "--",
                       label="body" if fr.body_given else "body origin (no body block)")]
    if fr.seabed is not None:
        handles.append(Line2D([], [], color="tan", lw=5, alpha=0.6, label="seabed"))
    if np.any(np.linalg.norm(fr.body_velocity, axis=1) > 0):
        handles.append(Line2D([], [], color=VELOCITY_COLOUR, lw=1.4, label="body velocity (direction)"))
    fig.legend(handles=handles, loc="upper left", fontsize=6.5, frameon=False, bbox_to_anchor=(0.0, 0.89))
    stamp = fig.text(0.99, 0.875, "", ha="right", va="top", fontsize=8, family="monospace")

    def show(k: int) -> None:
        body.set_segments([sc.box[k, [a, b]] for a, b in _BOX_EDGES])
        lines = []
        for i in range(len(fr.legs)):
            c = sc.chains[i][k]
            chains[i].set_data_3d(c[:, 0], c[:, 1], c[:, 2])
            segs[i].set_segments(list(sc.segments[i][k]))
            feet[i].set_data_3d(c[-1:, 0], c[-1:, 1], c[-1:, 2])
            lines += arrow_segments(sc.force_points[i][k], sc.forces[i][k])
        arrows.set_segments(lines)
        v = fr.body_velocity[k]
        u = float(np.linalg.norm(v))
        top = fr.body_position[k] + fr.body_rotation[k] @ np.array([0.0, 0.0, 0.5 * fr.body_size[2]])
        moving.set_segments(arrow_segments(top, 0.15 * sc.extent * v / u) if u > 0 else [])
        force = " ".join(f"{np.linalg.norm(leg.force[k]):.0f}" for leg in fr.legs)
        stamp.set_text(f"t = {fr.t[k]:5.2f} s of {fr.duration:.2f} s"
                       + (f"\nbody {u:.3f} m/s" if u > 0 else "")
                       + f"\n|F| [N]: {force}")

    return fig, show


def write_animation(frames: Frames, path: str | Path, fps: float = 10.0,
                    progress: Callable[[int], None] | None = None) -> Path:
    """Draw ``frames`` into ``path`` (``.gif``: Pillow; ``.mp4``: ffmpeg, see :func:`ffmpeg_available`) at
    ``fps`` frames per second, atomically (written aside, then moved into place). ``progress(k)`` is called
    after frame ``k`` is drawn."""
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in FORMATS:
        raise ValueError(f"unknown animation format {suffix!r}; expected one of {', '.join(FORMATS)}")
    scene = _Scene(frames)
    fig, show = _draw(frames, scene)

    def write(tmp: Path) -> None:
        if suffix == ".gif":
            writer = SharedPaletteGif(fps=fps)
        else:
            matplotlib.rcParams["animation.ffmpeg_path"] = ffmpeg_binary() or "ffmpeg"
            writer = animation.FFMpegWriter(fps=fps, codec="h264", extra_args=["-pix_fmt", "yuv420p"],
                                            metadata={"title": frames.title})
        with writer.saving(fig, str(tmp), DPI):
            for k in range(frames.count):
                show(k)
                writer.grab_frame()
                if progress is not None:
                    progress(k)

    try:
        return write_atomic(path, write)
    finally:
        plt.close(fig)
