"""``crabster-plan animate``: the frames are the model's (leg points, net fluid force), the GIF is what was asked
for and the same bytes run after run, and bad input is one line with exit code 2 and nothing written."""

from __future__ import annotations

import dataclasses
import json
import shutil
import sys
from pathlib import Path

import casadi as ca
import matplotlib
import numpy as np
import pytest
from PIL import Image

from crabster_plan.cli import main
from crabster_plan.commands.animate import folder_frames
from crabster_plan.io.animation import ffmpeg_available
from crabster_plan.model.hydrodynamics import RECOMMENDED
from crabster_plan.model.leg_model import LegModel
from crabster_plan.model.points import leg_points_body
from crabster_plan.motion.trajectory import Trajectory
from crabster_plan.plan.export import load_warm_start
from crabster_plan.plan.problem import load_problem
from crabster_plan.plan.run import animation_frames
from crabster_plan.stroke.problem import load_stroke_problem

ROOT = Path(__file__).resolve().parents[1]
REAR = ROOT / "results" / "rear_leg_swing"
HOVER = ROOT / "results" / "strokes" / "four_legs_hover"


def _points(model: LegModel, q: np.ndarray, which: str) -> np.ndarray:
    """leg_points_body at one posture, one call (not the mapped function the frames use)."""
    qs = ca.SX.sym("q", model.n)
    return np.asarray(ca.Function("p", [qs], [leg_points_body(model, qs, which)])(q))


def _check_stick(leg_frames, model: LegModel, q: np.ndarray) -> None:
    for k in range(q.shape[1]):
        chain = _points(model, q[:, k], "frames").T  # (n+1, 3)
        every = _points(model, q[:, k], "all").T  # frame origins after the base, then segment starts and ends
        np.testing.assert_allclose(leg_frames.chain[k], chain, rtol=0, atol=1e-12)
        np.testing.assert_allclose(leg_frames.segments[k].reshape(-1, 3), every[model.n:], rtol=0, atol=1e-12)


def test_plan_frames_are_the_models_points_and_force():
    fr = folder_frames(str(REAR), None, 10, 5, progress=False)
    problem = load_problem(ROOT / "problems" / "rear_leg_swing.yaml")
    knots = load_warm_start(REAR)
    traj = Trajectory(knots["t"], knots["q"], knots["qd"], knots["qdd"], problem.leg.joint_names)
    np.testing.assert_allclose(fr.t, np.linspace(0.0, 2.0, 5), rtol=0, atol=1e-12)
    q, qd, _ = traj.sample(fr.t)
    model = LegModel(problem.robot, problem.leg, RECOMMENDED)
    _check_stick(fr.legs[0], model, q)
    for k in range(fr.count):  # one state per call of the model's fluid_torque in CasADi's virtual machine
        F = np.asarray(model.fluid_torque(q[:, k], qd[:, k], problem.environment.flow, 0.0)[4]).ravel()
        np.testing.assert_allclose(fr.legs[0].force[k], F, rtol=0, atol=1e-12 * max(1.0, np.max(np.abs(F))))
    assert np.max(np.linalg.norm(fr.legs[0].force, axis=1)) > 1.0  # the swing moves: the water pushes back
    # the body at rest, level, at the origin; the seabed the problem's plane z = -0.65 m
    assert np.all(fr.body_position == 0) and np.allclose(fr.body_rotation, np.eye(3))
    np.testing.assert_allclose(fr.seabed[0], [0, 0, problem.seabed_z])
    np.testing.assert_allclose(fr.seabed[1], [0, 0, 1])
    assert not fr.body_given  # the rear-leg robot file has no body block


def test_stroke_frames_match_each_leg_model_and_the_swim():
    """The stroke's forces come from the canonical leg models turned by the base pose; here each leg's own model
    (base pose inside it) with the relative flow of a body swimming at U along the thrust direction."""
    fr = folder_frames(str(HOVER), None, 10, 4, progress=False)
    problem = load_stroke_problem(ROOT / "problems" / "stroke_four_legs_hover.yaml")
    period = json.loads((HOVER / "stroke.json").read_text())["period_s"]
    np.testing.assert_allclose(fr.t, np.arange(4) * period / 4, rtol=0, atol=1e-12)
    with np.load(HOVER / "stroke.npz") as z:
        tk, U = z["knot_t"], z["knot_U"]
        knots = {sl.name: [z[f"knot_{x}.{sl.name}"] for x in ("q", "qd", "qdd")] for sl in problem.legs}
    assert np.ptp(U) == 0 and U[0] == pytest.approx(0.15)  # prescribed speed
    flow = problem.environment.relative_flow(np.array(problem.direction) * U[0])
    assert [lf.name for lf in fr.legs] == [sl.name for sl in problem.legs]
    for sl, lf in zip(problem.legs, fr.legs, strict=True):
        q, qd, _ = Trajectory(tk, *knots[sl.name], sl.leg.joint_names).sample(fr.t)
        model = LegModel(problem.robot, sl.leg, RECOMMENDED)
        _check_stick(lf, model, q)
        for k in range(fr.count):  # fluid_torque in CasADi's virtual machine (the frames: compiled, canonical)
            F = np.asarray(model.fluid_torque(q[:, k], qd[:, k], flow, 0.0)[4]).ravel()
            np.testing.assert_allclose(lf.force[k], F, rtol=0, atol=1e-12 * max(1.0, np.max(np.abs(F))))
    # the body swims U t along body x (level): the closed form of the constant speed
    np.testing.assert_allclose(fr.body_position[:, 0], 0.15 * fr.t, rtol=0, atol=1e-12)
    np.testing.assert_allclose(fr.body_position[:, 1:], 0.0, atol=0)
    np.testing.assert_allclose(fr.body_velocity, np.tile([0.15, 0, 0], (4, 1)), rtol=0, atol=1e-15)
    assert fr.body_given and fr.body_size == (2.4, 2.0, 1.0)


def test_force_on_a_leg_at_rest_in_a_current_points_downstream():
    """A leg at rest in a current: each strip's drag is along the water's normal velocity and its lift normal to
    it, so the net force has a positive component along the current (against the leg's velocity relative to the
    water), at every posture."""
    problem = load_problem(ROOT / "problems" / "rear_leg_swing.yaml")
    current = np.array([0.3, -0.2, 0.05])
    problem = dataclasses.replace(problem, environment=dataclasses.replace(problem.environment,
                                                                           current_world=tuple(current)))
    rng = np.random.default_rng(7)
    lo, hi = problem.q_bounds
    q = rng.uniform(lo, hi, (6, problem.n)).T
    still = Trajectory(np.arange(6.0), q, np.zeros_like(q), np.zeros_like(q), problem.leg.joint_names)
    fr = animation_frames(problem, still, 6)  # frames at the knots: each a posture at rest
    F = fr.legs[0].force
    along = F @ current / np.linalg.norm(current)
    assert np.all(along > 1e-3), along
    np.testing.assert_allclose(fr.current, current)


def _animate(folder, out, *extra) -> int:
    return main(["animate", str(folder), "-o", str(out), "--quiet", *extra])


def test_gif_has_the_frames_asked_for_and_the_same_bytes(tmp_path, capsys):
    a, b = tmp_path / "a.gif", tmp_path / "sub" / "b.gif"
    assert _animate(REAR, a, "--frames", "4", "--fps", "5") == 0
    assert _animate(REAR, b, "--frames", "4", "--fps", "5") == 0
    assert a.read_bytes() == b.read_bytes()
    with Image.open(a) as im:
        assert im.format == "GIF" and im.n_frames == 4 and im.size == (640, 480)
        assert im.info["duration"] == 200 and im.info["loop"] == 0
        firsts = []
        for k in range(im.n_frames):
            im.seek(k)
            firsts.append(np.asarray(im.convert("RGB")))
    assert not np.array_equal(firsts[0], firsts[-1])  # the leg moved between the first and the last frame
    assert sorted(p.name for p in tmp_path.rglob("*")) == ["a.gif", "b.gif", "sub"]  # nothing left aside


def test_progress_on_a_pipe_is_a_line_per_quarter(tmp_path, capsys):
    assert main(["animate", str(REAR), "-o", str(tmp_path / "a.gif"), "--frames", "8"]) == 0
    err = capsys.readouterr().err
    assert "\r" not in err  # no tqdm bar redrawn on a pipe
    lines = [ln.rsplit("  ", 1)[0] for ln in err.splitlines() if "frame" in ln]  # the elapsed time cut off
    assert lines == ["rear_leg_swing: evaluating the exact model at 8 frames",
                     *(f"rear_leg_swing: drawing: [{k}/8] frame {k}" for k in (2, 4, 6, 8))]


def _one_error(capsys) -> str:
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("crabster-plan: error: "), err
    return err[0]


def test_not_an_output_folder(tmp_path, capsys):
    out = tmp_path / "x.gif"
    assert _animate(tmp_path, out) == 2
    assert "expected an output folder of crabster-plan solve, stroke or gait" in _one_error(capsys)
    assert _animate(tmp_path / "missing", out) == 2
    assert "is not a folder" in _one_error(capsys)
    assert _animate(HOVER.parent, out) == 2  # the stroke command's top folder: name the problems' folders
    assert "four_legs_hover" in _one_error(capsys)
    assert not out.exists()


def test_bad_output_names(tmp_path, capsys):
    for name in ("x.png", "x"):
        assert _animate(REAR, tmp_path / name) == 2
        assert "expected a .gif file" in _one_error(capsys)
    (tmp_path / "d.gif").mkdir()
    assert _animate(REAR, tmp_path / "d.gif") == 2
    assert "got an existing folder" in _one_error(capsys)
    assert _animate(REAR, tmp_path / "y.gif", "--frames", "1") == 2
    assert "--frames" in _one_error(capsys)
    assert _animate(REAR, tmp_path / "y.gif", "--fps", "0") == 2
    assert "--fps" in _one_error(capsys)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["d.gif"]


def test_mp4_without_an_encoder(tmp_path, capsys, monkeypatch):
    # a machine without an encoder: no ffmpeg on the PATH and no imageio-ffmpeg
    monkeypatch.setitem(matplotlib.rcParams, "animation.ffmpeg_path", "no-such-ffmpeg")
    monkeypatch.setitem(sys.modules, "imageio_ffmpeg", None)
    assert not ffmpeg_available()
    assert _animate(REAR, tmp_path / "x.mp4") == 2
    line = _one_error(capsys)
    assert "-o" in line and "no MP4 encoder is installed" in line and ".gif" in line
    assert not any(tmp_path.iterdir())


@pytest.mark.skipif(not ffmpeg_available(), reason="no ffmpeg binary (pip install imageio-ffmpeg)")
def test_mp4_with_ffmpeg(tmp_path):
    assert _animate(REAR, tmp_path / "x.mp4", "--frames", "4", "--fps", "5") == 0
    imageio_ffmpeg = pytest.importorskip("imageio_ffmpeg")
    frames, seconds = imageio_ffmpeg.count_frames_and_secs(str(tmp_path / "x.mp4"))
    assert frames == 4 and seconds == pytest.approx(0.8, abs=0.05)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["x.mp4"]  # nothing left aside


def test_changed_problem_is_refused(tmp_path, capsys):
    """The problem file is found as `plot` finds it, and refused when it changed since the solve."""
    folder = tmp_path / "results" / "rear"
    shutil.copytree(REAR, folder)
    (tmp_path / "problems").mkdir()
    text = (ROOT / "problems" / "rear_leg_swing.yaml").read_text()
    (tmp_path / "problems" / "rear_leg_swing.yaml").write_text(text + "\n# changed\n")
    meta = json.loads((folder / "solution.json").read_text())
    meta["problem_file_from_output"] = "../../problems/rear_leg_swing.yaml"
    (folder / "solution.json").write_text(json.dumps(meta))
    assert _animate(folder, tmp_path / "x.gif") == 2
    assert "changed since it was solved" in _one_error(capsys)
    assert not (tmp_path / "x.gif").exists()
