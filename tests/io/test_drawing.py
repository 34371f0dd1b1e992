"""Figures drawn in forked children (crabster_plan/io/drawing.py): the same bytes as drawn in the caller, a
failure raised in the caller, the children killed when the caller's work fails."""

from __future__ import annotations

import os
import time
from pathlib import Path

import numpy as np
import pytest

from crabster_plan.io.drawing import Drawing, FigureError, parallel_figures

pytestmark = pytest.mark.skipif(not parallel_figures(), reason="needs fork and two cores")


def _figure(path: Path, seed: int) -> None:
    from crabster_plan.io.figures import plt, save_figure

    rng = np.random.default_rng(seed)
    fig, ax = plt.subplots(figsize=(4, 3))
    ax.plot(rng.normal(size=50).cumsum(), label=f"seed {seed}")
    ax.legend()
    save_figure(fig, path)


def _fails(path: Path) -> None:
    raise ValueError(f"no figure for {path.name}")


def _slow(path: Path) -> None:
    path.write_text(str(os.getpid()))
    time.sleep(30)
    path.write_text("finished")


def test_children_draw_the_same_bytes_as_the_caller(tmp_path):
    for mode in ("serial", "forked"):
        (tmp_path / mode).mkdir()
        with Drawing(parallel=mode == "forked") as draw:
            for seed in range(3):
                draw.submit(f"figure {seed}", _figure, tmp_path / mode / f"f{seed}.png", seed)
    for seed in range(3):
        a = (tmp_path / "serial" / f"f{seed}.png").read_bytes()
        b = (tmp_path / "forked" / f"f{seed}.png").read_bytes()
        assert len(a) > 1000 and a == b


def test_a_failing_figure_is_raised_with_its_traceback(tmp_path):
    with (pytest.raises(FigureError, match=r"(?s)joints: .*ValueError: no figure for joints.png"),
          Drawing(parallel=True) as draw):
        draw.submit("joints", _fails, tmp_path / "joints.png")
        draw.submit("fine", _figure, tmp_path / "fine.png", 0)
    assert (tmp_path / "fine.png").stat().st_size > 1000  # the others still finish


def test_an_error_in_the_caller_kills_the_children(tmp_path):
    marker = tmp_path / "slow.txt"
    t0 = time.perf_counter()
    with pytest.raises(KeyError), Drawing(parallel=True) as draw:
        draw.submit("slow", _slow, marker)
        for _ in range(200):  # wait for the child to have started
            if marker.exists():
                break
            time.sleep(0.02)
        raise KeyError("the run failed")
    assert time.perf_counter() - t0 < 10
    pid = int(marker.read_text())
    with pytest.raises(ProcessLookupError):
        os.kill(pid, 0)


def test_early_imports_finish_before_a_child_is_forked(tmp_path):
    """Modules imported in a thread while the caller works are complete, and the thread gone, before the first
    fork (a fork while another thread holds an import lock would leave the child unable to import)."""
    import sys

    from crabster_plan.io import drawing

    sys.modules.pop("colorsys", None)
    drawing.import_early("colorsys", "no_such_module_here")
    assert drawing._importing  # running or done, not yet joined
    with Drawing() as draw:
        draw.submit("figure", _figure, tmp_path / "f.png", 1)
        assert not drawing._importing and "colorsys" in sys.modules
    assert (tmp_path / "f.png").stat().st_size > 1000
