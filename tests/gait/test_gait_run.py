"""``crabster-plan gait`` end to end on the test hexapod (one leg file, 8 intervals): the gait it exports walks
(checked again here from the exported files, with the exact model's numbers), costs less per metre than the
textbook tripod, and the run discipline holds (one run per folder, bad places refused before the work)."""

from __future__ import annotations

import csv
import json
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
