"""``crabster-plan gait`` end to end on the test hexapod (one leg file, 8 intervals): the gait it exports walks
(checked again here from the exported files, with the exact model's numbers), costs less per metre than the
textbook tripod, and the run discipline holds (one run per folder, bad places refused before the work)."""

from __future__ import annotations

import csv
import json
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

HERE = Path(__file__).resolve().parent
PROBLEM = HERE / "hexapod_tripod.yaml"


def _run(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "crabster_plan", *map(str, args)], capture_output=True, text=True,
                          cwd=cwd, env={**__import__("os").environ, "MPLBACKEND": "Agg"})


@pytest.fixture(scope="module")
def gait_folder(tmp_path_factory):
    out = tmp_path_factory.mktemp("gait") / "hexapod"
    r = _run("gait", PROBLEM, "-o", out, "--no-endurance")
    assert r.returncode == 0, r.stderr[-3000:]
    return out, r


def test_the_exported_gait_walks(gait_folder):
    out, r = gait_folder
    meta = json.loads((out / "gait.json").read_text())
    assert meta["verified"] is True
    ver = meta["verification"]
    assert ver["stance_slip_m"] < 5e-3 and ver["max_friction_usage"] <= 1.001
    assert ver["min_normal_force_N"] >= 20 * 0.999 and ver["min_tipover_margin_m"] > 0
    # zero wherever a foot is loaded; at a tripod's handover instants (no support) the interpolated motion is off
    # free flight by a fraction of a newton
    assert ver["body_residual_force_N"] < 1e-3 * ver["weight_in_water_N"]
    ex, base = meta["exact"], meta["baseline"]
    # an optimised gait at the same speed and period costs less per metre than the textbook tripod
    assert ex["speed_m_s"] == pytest.approx(0.1, rel=1e-9) and base["speed_m_s"] == pytest.approx(0.1, rel=1e-9)
    assert 0 < ex["cost_of_transport_J_m"] < base["cost_of_transport_J_m"]
    assert "textbook tripod" in r.stdout and "cost of transport" in r.stdout


def test_the_legs_files_hold_fixed_stance_feet_and_balance(gait_folder):
    out, _ = gait_folder
    with np.load(out / "gait.npz") as z:
        feet, forces, stance, t = z["feet"], z["forces"], z["stance"], z["t"]
        pose = z["pose"]
    legs = sorted((out / "legs").glob("*.csv"))
    assert len(legs) == 6
    for i in range(feet.shape[1]):
        on = stance[i]
        assert np.all(np.abs(feet[2, i, on]) < 5e-3)  # on the seabed
        assert np.all(forces[:, i, ~on] == 0)  # no force in the air
    # the advance of one stride per cycle, the rest periodic
    assert pose[0, -1] - pose[0, 0] == pytest.approx(0.6, rel=1e-6)
    np.testing.assert_allclose(pose[2:, -1], pose[2:, 0], atol=1e-9)
    with open(legs[0]) as fh:
        rows = list(csv.reader(fh))
    assert rows[0][0] == "t" and "stance" in rows[0] and len(rows) == t.size + 1


def test_figures_and_animation_are_written(gait_folder):
    out, _ = gait_folder
    for name in ("gait_diagram", "foot_forces", "body_pose", "torques", "postures", "tipover"):
        assert (out / f"{name}.png").stat().st_size > 10_000
    assert (out / "animation.gif").stat().st_size > 10_000


def test_a_campaign_reads_the_key_figures_of_a_gait_folder_from_its_gait_json(gait_folder, tmp_path):
    """``crabster-plan campaign``'s gait kind reads a finished case folder's own ``gait.json``: the exact model's
    figures, the textbook tripod's, the saving, the fastest scaling and the solver's, and NaN for a study the run
    did not do (the fixture ran without endurance; a copy without the baseline)."""
    import math

    from crabster_plan.campaign.kinds import KINDS

    out, _ = gait_folder
    meta = json.loads((out / "gait.json").read_text())
    kind = KINDS["gait"]
    fig = kind.figures(out)
    assert set(kind.metrics) <= set(fig) and fig["verified"] is True
    for key in ("cost_of_transport_J_m", "mean_electrical_power_W", "mean_drag_power_W", "peak_torque_ratio",
                "peak_envelope_ratio", "peak_friction_usage", "min_tipover_margin_m", "mean_body_height_m"):
        assert fig[key] == meta["exact"][key], key
    # the cost of transport is the mean electrical power over the speed (J/m = W / (m/s))
    assert fig["cost_of_transport_J_m"] == pytest.approx(fig["mean_electrical_power_W"] / meta["exact"]["speed_m_s"],
                                                         rel=1e-12)
    b = meta["baseline"]["cost_of_transport_J_m"]
    assert fig["textbook_cost_of_transport_J_m"] == b
    assert fig["cost_of_transport_saving"] == pytest.approx(1 - fig["cost_of_transport_J_m"] / b, rel=1e-12)
    assert 0 < fig["cost_of_transport_saving"] < 1
    assert fig["fastest_scale"] == meta["fastest_cycle"]["scale"] >= 1
    # the campaign table's version columns: the package's own version too, not only its dependencies'
    from crabster_plan.io.versions import package_version

    assert fig["versions"]["crabster_plan"] == package_version() and fig["versions"]["casadi"]
    assert math.isnan(fig["strongest_head_current_m_s"]) and "endurance" not in meta
    s = meta["solver"]
    assert (fig["objective"], fig["iterations"], fig["solve_time_s"]) == (s["objective"], s["iterations"],
                                                                          s["solve_time_s"])
    bare = tmp_path / "bare"
    bare.mkdir()
    del meta["baseline"], meta["saving"]
    (bare / "gait.json").write_text(json.dumps(meta))
    got = kind.figures(bare)
    assert math.isnan(got["textbook_cost_of_transport_J_m"]) and math.isnan(got["cost_of_transport_saving"])
    assert got["cost_of_transport_J_m"] == fig["cost_of_transport_J_m"]


def test_a_file_as_output_folder_is_refused_before_the_work(tmp_path):
    f = tmp_path / "file"
    f.write_text("x")
    r = _run("gait", PROBLEM, "-o", f)
    assert r.returncode == 2
    assert "expected an output folder" in r.stderr and "Traceback" not in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1


def test_a_foreign_folder_is_not_replaced(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    (out / "notes.txt").write_text("mine")
    r = _run("gait", PROBLEM, "-o", out, "--no-endurance", "--no-plots")
    assert r.returncode == 2 and "notes.txt" in r.stderr
    assert (out / "notes.txt").read_text() == "mine"


# ---- plot: the figures of a gait folder again --------------------------------------------------------------------
FIGURES = ("gait_diagram.png", "foot_forces.png", "body_pose.png", "torques.png", "postures.png", "tipover.png",
           "animation.gif")


def _copy(src: Path, dst: Path) -> Path:
    shutil.copytree(src, dst)
    return dst


def _snapshot(folder: Path) -> dict[str, bytes]:
    return {str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}


def _leftovers(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.parent.iterdir() if p.name.startswith(f".{folder.name}."))


def test_the_redraws_evaluation_is_the_exported_one(gait_folder):
    """What the redraw computes from the exported record with the exact model equals what the run exported: the
    joint torques, the feet (from the joints by the kinematics), the body's Newton-Euler residual and the key
    figures of ``gait.json`` (the textbook tripod's curves, evaluated again from the run's period, stride and
    samples, are checked by the byte-identical figures above)."""
    from crabster_plan.gait.evaluate import ExactGait
    from crabster_plan.gait.problem import load_gait_problem
    from crabster_plan.gait.run import exported_evaluation, load_exported_gait, summary

    out, _ = gait_folder
    meta = json.loads((out / "gait.json").read_text())
    problem = load_gait_problem(PROBLEM, intervals=meta["solver"]["intervals"])
    record, arrays = load_exported_gait(problem, out)
    assert record == meta
    ev = exported_evaluation(ExactGait(problem), record, arrays)
    with np.load(out / "gait.npz") as z:
        tau = np.vstack([ev.tau[leg.name] for leg in problem.legs])
        scale = np.abs(z["tau"]).max()
        assert scale > 1.0
        np.testing.assert_allclose(tau, z["tau"], rtol=0, atol=1e-9 * scale)
        np.testing.assert_allclose(ev.feet, z["feet"], rtol=0, atol=1e-12)
        np.testing.assert_allclose(ev.body_residual, z["body_residual"], rtol=0, atol=1e-9 * scale)
    got = summary(ev)
    assert set(got) == set(meta["exact"])
    for key, want in meta["exact"].items():
        assert got[key] == pytest.approx(want, rel=1e-12, abs=1e-12), key


def test_plot_redraws_each_gait_of_a_folder_of_gaits(gait_folder, tmp_path):
    """A folder of several gaits (``DIR/<problem>/``, ``summary.md``, ``summary.csv``) redraws each subfolder,
    exactly the figures the gait command drew, through the same drawing function from the exported gait, the
    folder replaced in one step: each figure a new file, every other file untouched (linked). A gait run without
    the baseline (``gait.json`` without ``baseline``, as ``--no-baseline`` writes) is drawn without the textbook
    curves: the gait diagram (no baseline in it) the same bytes (Agg is deterministic), the foot forces not. (One
    redraw: the animation alone takes 10 s of drawing here.)"""
    src, _ = gait_folder
    top = tmp_path / "gaits"
    sub = _copy(src, top / "hexapod_tripod")
    (top / "summary.md").write_text("# Walking gaits\n")
    (top / "summary.csv").write_text("problem\nhexapod_tripod\n")
    meta = json.loads((sub / "gait.json").read_text())
    del meta["baseline"], meta["saving"]
    (sub / "gait.json").write_text(json.dumps(meta))
    before = _snapshot(top)
    assert sorted(n for n in before if n.endswith((".png", ".gif"))) == sorted(f"hexapod_tripod/{n}" for n in FIGURES)
    inodes = {n: (top / n).stat().st_ino for n in before}
    r = _run("plot", top)
    assert r.returncode == 0, r.stderr[-3000:]
    wrote = sorted(Path(line.split(" ", 1)[1]).relative_to(top).as_posix() for line in r.stdout.splitlines()
                   if line.startswith("wrote "))
    assert wrote == sorted(f"hexapod_tripod/{n}" for n in FIGURES)
    assert "textbook tripod" not in r.stderr
    after = _snapshot(top)
    assert set(after) == set(before)
    assert all(after[n] == before[n] for n in before if not n.endswith((".png", ".gif")))
    assert after["hexapod_tripod/gait_diagram.png"] == before["hexapod_tripod/gait_diagram.png"]
    assert after["hexapod_tripod/foot_forces.png"] != before["hexapod_tripod/foot_forces.png"]
    figures = {f"hexapod_tripod/{n}" for n in FIGURES}
    assert all((top / n).stat().st_ino != inodes[n] for n in figures)  # drawn anew
    assert all((top / n).stat().st_ino == inodes[n] for n in before if n not in figures)  # linked, not rewritten
    assert _leftovers(top) == []


def test_ctrl_c_while_redrawing_a_gait_leaves_the_folder_byte_identical(gait_folder, tmp_path, capsys, monkeypatch):
    import crabster_plan.gait.run as gait_run
    from crabster_plan.cli import main

    def interrupt(*args, **kwargs):
        raise KeyboardInterrupt

    src, _ = gait_folder
    out = _copy(src, tmp_path / "hexapod")
    before = _snapshot(out)
    monkeypatch.setattr(gait_run, "evaluate_textbook", interrupt)  # inside the transaction, the files linked
    capsys.readouterr()
    assert main(["plot", str(out)]) == 130
    assert capsys.readouterr().err.strip().splitlines()[-1] == "crabster-plan: interrupted"
    assert _snapshot(out) == before
    assert _leftovers(out) == []


def _no_record(folder: Path) -> tuple[str, ...]:
    for name in ("gait.json", "gait.npz"):
        (folder / name).unlink()
    return str(folder), "expected an output folder", "gait.json"


def _corrupt_record(folder: Path) -> tuple[str, ...]:
    text = (folder / "gait.json").read_text()
    (folder / "gait.json").write_text(text[: len(text) // 2])
    return str(folder / "gait.json"), "expected the gait.json of a crabster-plan gait"


def _missing_problem(folder: Path) -> tuple[str, ...]:
    meta = json.loads((folder / "gait.json").read_text())
    meta["problem_file"] = str(folder.parent / "gone.yaml")
    (folder / "gait.json").write_text(json.dumps(meta))
    return f"{folder / 'gait.json'}: problem_file", "gone.yaml is not found", "--problem"


def _no_arrays(folder: Path) -> tuple[str, ...]:
    (folder / "gait.npz").unlink()
    return str(folder / "gait.npz"), "expected the gait.npz of a crabster-plan gait run of hexapod_tripod"


def _corrupt_arrays(folder: Path) -> tuple[str, ...]:
    (folder / "gait.npz").write_bytes(b"PK\x03\x04 not a zip")
    return str(folder / "gait.npz"), "expected the gait.npz of a crabster-plan gait run of hexapod_tripod"


def _other_legs(folder: Path) -> tuple[str, ...]:
    with np.load(folder / "gait.npz") as z:
        arrays = dict(z)
    arrays["joint_names"] = arrays["joint_names"][::-1]
    np.savez(folder / "gait.npz", **arrays)
    return str(folder / "gait.npz"), "expected the gait.npz", "joints"


@pytest.mark.parametrize("spoil", [_no_record, _corrupt_record, _missing_problem, _no_arrays, _corrupt_arrays,
                                   _other_legs])
def test_plot_of_a_bad_gait_folder_is_one_line_exit_2(gait_folder, tmp_path, capsys, spoil):
    from crabster_plan.cli import main

    src, _ = gait_folder
    out = _copy(src, tmp_path / "hexapod")
    named = spoil(out)
    before = _snapshot(out)
    capsys.readouterr()
    assert main(["plot", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and all(s in err[0] for s in named), err
    assert _snapshot(out) == before
    assert _leftovers(out) == []


def test_animate_draws_a_gait_folder_whose_stance_feet_stand_on_the_seabed(gait_folder, tmp_path):
    """``crabster-plan animate`` on a gait folder: one cycle of frames from the exported gait through the exact
    model; each frame's body is the exported pose at its instant and every stance foot (``position + R
    chain[-1]``) stands on the seabed plane ``z = 0``; the GIF has the frames asked for."""
    from PIL import Image

    from crabster_plan.commands.animate import folder_frames

    out, _ = gait_folder
    fr = folder_frames(str(out), None, 10, 6, progress=False)
    with np.load(out / "gait.npz") as z:
        t, pose, stance = z["t"], z["pose"], z["stance"].astype(bool)
    idx = [int(np.argmin(np.abs(t - tk))) for tk in fr.t]
    assert fr.count == 6 and fr.t[0] == 0.0 and fr.t[-1] < t[-1]
    np.testing.assert_allclose(fr.body_position, pose[0:3, idx].T, rtol=0, atol=1e-12)
    on_bed = 0
    for i, leg in enumerate(fr.legs):
        for f, k in enumerate(idx):
            foot = fr.body_position[f] + fr.body_rotation[f] @ leg.chain[f, -1]
            if stance[i, k]:
                assert abs(foot[2]) < 5e-3, (leg.name, fr.t[f], foot)
                on_bed += 1
            else:
                assert foot[2] > -5e-3
    assert on_bed >= 6 * 3  # a tripod: at least three feet down at every instant
    gif = tmp_path / "gait.gif"
    r = _run("animate", out, "-o", gif, "--frames", "6", "--quiet")
    assert r.returncode == 0, r.stderr[-2000:]
    assert Image.open(gif).n_frames == 6
