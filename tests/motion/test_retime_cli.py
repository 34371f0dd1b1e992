"""The ``retime`` subcommand end to end, its one-line errors, and a smoke run of ``bench_retime``.

A coarse rear-leg problem (``problems/rear_leg_swing.yaml`` with 15 transcription intervals) is solved once per
module; its output folder is retimed through :func:`crabster_plan.cli.main`. Electrical power is recomputed
here from the robot's actuator data (MODEL.md §9): ``i = tau / (G eta k_t)``, ``p = tau qd``,
``P = sum(p / eta + R i^2)`` motoring and ``sum(eta p + R i^2)`` braking.
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
import re
import subprocess
import sys
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
import yaml

from crabster_plan.cli import main
from crabster_plan.model.robot_file import load_robot

ROOT = Path(__file__).resolve().parents[2]
REAR = str(ROOT / "problems" / "robots" / "cr6000_rear_leg.yaml")
PROBLEM = ROOT / "problems" / "rear_leg_swing.yaml"
RETIMED_FILES = ("retimed.csv", "retimed.npz", "retimed.json", "phase_plane.png", "retimed_limits.png")


def read_csv(path: Path) -> dict[str, np.ndarray]:
    rows = list(csv.reader(io.StringIO(path.read_text(encoding="utf-8"))))
    header, data = rows[0], np.array([[float(v) for v in r] for r in rows[1:]])
    return {h: data[:, i] for i, h in enumerate(header)}


def retime_cli(source: str, out: Path, *extra: str) -> int:
    return main(["retime", source, "--robot", REAR, "-o", str(out), *extra])


@pytest.fixture(scope="module")
def solved(tmp_path_factory) -> Path:
    """Output folder of a quick solve of the rear-leg problem with 15 intervals."""
    folder = tmp_path_factory.mktemp("retime_cli")
    data = yaml.safe_load(PROBLEM.read_text(encoding="utf-8"))
    data["robot"] = REAR  # absolute: the copy lives elsewhere
    data["transcription"]["intervals"] = 15
    problem = folder / "rear_leg_swing_15.yaml"
    problem.write_text(yaml.safe_dump(data, sort_keys=False), encoding="utf-8")
    out = folder / "solve"
    assert main(["solve", str(problem), "-o", str(out), "--no-retime", "--no-plots", "--quiet"]) == 0
    assert (out / "trajectory.npz").exists()
    return out


@pytest.fixture(scope="module")
def fastest(solved, tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("retimed_fastest")
    assert retime_cli(str(solved), out) == 0
    return out


# ---- (a) a solve folder --------------------------------------------------------------------------------------
def test_retime_a_solve_folder_writes_everything(fastest):
    for name in RETIMED_FILES:
        assert (fastest / name).stat().st_size > 0, name
    assert not (fastest / "retimed_UNVERIFIED.csv").exists()
    info = json.loads((fastest / "retimed.json").read_text(encoding="utf-8"))
    assert info["verified"] is True and info["retime"]["valid"] is True
    # no --duration: as fast as the actuators allow
    assert info["retime"]["duration_s"] == pytest.approx(info["retime"]["minimum_duration_s"], rel=1e-12)
    assert info["retime"]["worst_torque_ratio"] <= 1 + 1e-3
    cols = read_csv(fastest / "retimed.csv")
    assert cols["time_s"][0] == 0.0
    assert cols["time_s"][-1] == pytest.approx(info["retime"]["duration_s"], rel=1e-9)
    with np.load(fastest / "retimed.npz") as z:
        assert z["t"][-1] == pytest.approx(info["retime"]["duration_s"], rel=1e-12)


def test_prescribed_duration(solved, fastest, tmp_path):
    fast = json.loads((fastest / "retimed.json").read_text(encoding="utf-8"))["retime"]["duration_s"]
    assert fast < 3.0
    assert retime_cli(str(solved), tmp_path, "--duration", "3.0") == 0
    cols = read_csv(tmp_path / "retimed.csv")
    assert cols["time_s"][-1] == pytest.approx(3.0, abs=1e-9)
    info = json.loads((tmp_path / "retimed.json").read_text(encoding="utf-8"))
    assert info["verified"] is True and info["retime"]["duration_s"] == pytest.approx(3.0, rel=1e-12)
    assert info["retime"]["minimum_duration_s"] == pytest.approx(fast, rel=1e-9)


def test_controller_rate_rows_and_electrical_power(solved, tmp_path):
    dt = 0.01
    assert retime_cli(str(solved), tmp_path, "--dt", str(dt)) == 0
    T = json.loads((tmp_path / "retimed.json").read_text(encoding="utf-8"))["retime"]["duration_s"]
    cols = read_csv(tmp_path / "retimed.csv")
    whole = math.floor(T / dt + 1e-9)
    expected = whole + 1 + (1 if whole * dt < T - 1e-12 else 0)
    assert cols["time_s"].size == expected
    assert np.allclose(np.diff(cols["time_s"][:whole + 1]), dt, atol=1e-9)
    assert cols["time_s"][-1] == pytest.approx(T, abs=1e-9)

    leg = load_robot(REAR).leg()
    assert "electrical_power_W" in cols
    power = np.zeros(cols["time_s"].size)
    for j in leg.joints:
        a = j.actuator
        assert a is not None and a.torque_constant is not None and a.resistance is not None
        tau, qd = cols[f"tau_{j.name}_N_m"], cols[f"qd_{j.name}_rad_s"]
        current = tau / (a.gear_ratio * a.efficiency * a.torque_constant)
        np.testing.assert_allclose(cols[f"current_{j.name}_A"], current, rtol=1e-6, atol=1e-6)
        p = tau * qd
        power += np.where(p > 0, p / a.efficiency, a.efficiency * p) + a.resistance * current**2
    np.testing.assert_allclose(cols["electrical_power_W"], power, rtol=1e-6, atol=1e-6)
    assert np.max(np.abs(power)) > 1.0  # the check is not vacuous
    with np.load(tmp_path / "retimed.npz") as z:  # full precision
        assert z["t"].size == expected
        np.testing.assert_allclose(z["electrical_power"], cols["electrical_power_W"], rtol=1e-8, atol=1e-8)


# ---- (b) a waypoint CSV --------------------------------------------------------------------------------------
WAYPOINTS_DEG = ((-40.0, 20.0, -40.0, 0.0), (-15.0, 30.0, -55.0, 10.0), (15.0, 30.0, -55.0, 10.0),
                 (40.0, 20.0, -40.0, 0.0))


def test_waypoint_csv_in_degrees(tmp_path):
    src = tmp_path / "waypoints.csv"
    src.write_text("q1,q2,q3,q4\n" + "".join(",".join(f"{v:g}" for v in w) + "\n" for w in WAYPOINTS_DEG),
                   encoding="utf-8")
    out = tmp_path / "out"
    assert retime_cli(str(src), out, "--gridpoints", "300") == 0
    info = json.loads((out / "retimed.json").read_text(encoding="utf-8"))
    assert info["verified"] is True and info["source"] == str(src)
    cols = read_csv(out / "retimed.csv")
    names = load_robot(REAR).leg().joint_names
    q = np.array([cols[f"q_{nm}_rad"] for nm in names])
    np.testing.assert_allclose(q[:, 0], np.radians(WAYPOINTS_DEG[0]), atol=1e-9)
    np.testing.assert_allclose(q[:, -1], np.radians(WAYPOINTS_DEG[-1]), atol=1e-9)
    qd = np.array([cols[f"qd_{nm}_rad_s"] for nm in names])
    np.testing.assert_allclose(qd[:, [0, -1]], 0.0, atol=1e-9)


def retimed_q(out: Path) -> np.ndarray:
    with np.load(out / "retimed.npz") as z:
        return np.array(z["q"])


def test_shipped_example_waypoints(tmp_path):
    """``problems/waypoints_rear_leg.csv`` (README's example): retimed and verified; the motion starts and ends
    at its first and last waypoints, read here with the csv module."""
    example = ROOT / "problems" / "waypoints_rear_leg.csv"
    rows = [r for r in csv.reader(io.StringIO(example.read_text(encoding="utf-8"))) if r and not r[0].startswith("#")]
    names = load_robot(REAR).leg().joint_names
    assert sorted(rows[0]) == sorted(names)
    wp = np.radians([[float(v) for v in r] for r in rows[1:]])[:, [rows[0].index(nm) for nm in names]]
    out = tmp_path / "out"
    assert retime_cli(str(example), out, "--gridpoints", "100") == 0
    info = json.loads((out / "retimed.json").read_text(encoding="utf-8"))
    assert info["verified"] is True
    q = retimed_q(out)
    np.testing.assert_allclose(q[:, 0], wp[0], atol=1e-12)
    np.testing.assert_allclose(q[:, -1], wp[-1], atol=1e-12)


def test_waypoint_header_variants_give_the_same_path(tmp_path):
    """Columns by index, by joint name in another order with a time column, and radians with --rad: the same
    retimed motion, bit for bit or to roundoff."""
    names = load_robot(REAR).leg().joint_names
    order = [2, 0, 3, 1]
    rows_named = [[w[k] for k in order] for w in WAYPOINTS_DEG]
    index = write_waypoints(tmp_path / "index.csv", "q1,q2,q3,q4", WAYPOINTS_DEG)
    named = tmp_path / "named.csv"
    named.write_text("# comment\n\nt," + ",".join(names[k] for k in order) + "\n"
                     + "".join(f"{i}," + ",".join(f"{v:g}" for v in r) + "\n" for i, r in enumerate(rows_named)),
                     encoding="utf-8")
    rad = tmp_path / "rad.csv"
    rad.write_text(",".join(names) + "\n" + "".join(",".join(repr(float(math.radians(v))) for v in w) + "\n"
                                                     for w in WAYPOINTS_DEG), encoding="utf-8")
    outs = {}
    for key, src, extra in (("index", index, ()), ("named", str(named), ()), ("rad", str(rad), ("--rad",))):
        outs[key] = tmp_path / f"out_{key}"
        assert retime_cli(src, outs[key], "--gridpoints", "60", *extra) == 0, key
    q = {k: retimed_q(v) for k, v in outs.items()}
    np.testing.assert_array_equal(q["named"], q["index"])
    np.testing.assert_allclose(q["rad"], q["index"], atol=1e-12)
    np.testing.assert_allclose(q["index"][:, 0], np.radians(WAYPOINTS_DEG[0]), atol=1e-12)


BAD_WAYPOINTS = {
    "unknown-name": ("hip_yaw,hip_pitch,knee,rol\n0,0,0,0\n10,10,10,10\n",
                     r"header, column 4 \('rol'\): unknown column \(did you mean 'roll'\?\); expected the joint names "
                     r"of leg rear \(hip_yaw, hip_pitch, knee, roll\) or q1\.\.q4"),
    "missing-name": ("knee,hip_yaw,roll\n0,0,0\n10,10,10\n", r"header: missing hip_pitch; expected the joint names"),
    "index-beyond-the-leg": ("q1,q2,q3,q4,q5\n0,0,0,0,0\n1,1,1,1,1\n", r"header, column 5 \('q5'\): unknown column"),
    "names-and-indices": ("q1,hip_pitch,knee,roll\n0,0,0,0\n1,1,1,1\n", r"header: expected either the joint names "
                          r"or q1\.\.q4, not both"),
    "joint-twice": ("knee,hip_yaw,hip_pitch,roll,knee\n0,0,0,0,0\n1,1,1,1,1\n",
                    r"header, column 5 \('knee'\): joint knee is already in column 1"),
    "bad-number": ("# a comment\nhip_yaw,hip_pitch,knee,roll\n0,0,0,0\n\n10,1O,10,10\n",
                   r"line 5, column hip_pitch: expected a number, got '1O'"),
    "missing-value": ("q1,q2,q3,q4\n0,0,0,0\n10,10,10\n", r"line 3, column q4: expected a number, got ''"),
    "too-many-values": ("q1,q2,q3,q4\n0,0,0,0\n10,10,10,10,10\n", r"line 3: expected 4 values \(one per header "
                        r"column\), got 5"),
    "infinite": ("q1,q2,q3,q4\n0,0,0,0\n10,inf,10,10\n", r"line 3, column q2: expected a finite number, got 'inf'"),
}


@pytest.mark.parametrize("case", sorted(BAD_WAYPOINTS))
def test_bad_waypoint_file_is_one_line_exit_2(tmp_path, capsys, case):
    text, expected = BAD_WAYPOINTS[case]
    src = tmp_path / f"{case}.csv"
    src.write_text(text, encoding="utf-8")
    capsys.readouterr()
    assert retime_cli(str(src), tmp_path / "out") == 2
    err = capsys.readouterr().err
    lines = err.splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"crabster-plan: error: {src}: "), err
    assert re.search(expected, lines[0]), lines[0]
    assert not (tmp_path / "out").exists()


# ---- (c) bad input: one line on stderr, no traceback ---------------------------------------------------------
def cli(*args: str) -> subprocess.CompletedProcess:
    env = dict(os.environ, PYTHONWARNINGS="ignore")
    return subprocess.run([sys.executable, "-m", "crabster_plan", "retime", *args], cwd=ROOT, env=env,
                          capture_output=True, text=True, timeout=120)


def write_waypoints(path: Path, header: str, rows) -> str:
    path.write_text(header + "\n" + "".join(",".join(f"{v:g}" for v in r) + "\n" for r in rows), encoding="utf-8")
    return str(path)


def bad_cases(tmp_path: Path, solved: Path) -> dict[str, tuple[tuple[str, ...], tuple[str, ...]]]:
    good = write_waypoints(tmp_path / "good.csv", "q1,q2,q3,q4", WAYPOINTS_DEG)
    missing = write_waypoints(tmp_path / "missing.csv", "q1,q2,q3", [w[:3] for w in WAYPOINTS_DEG])
    out = str(tmp_path / "out")
    return {
        "missing-column": ((missing, "--robot", REAR, "-o", out), ("missing.csv", "q4")),
        "unknown-leg": ((good, "--robot", REAR, "--leg", "middle_centre", "-o", out), ("'middle_centre'", "rear")),
        "duration-too-short": ((str(solved), "--robot", REAR, "--duration", "0.05", "-o", out),
                               ("0.05", "shorter than the fastest")),
    }


@pytest.mark.parametrize("case", ("missing-column", "unknown-leg", "duration-too-short"))
def test_bad_input_is_one_line_without_traceback(tmp_path, solved, case):
    args, needles = bad_cases(tmp_path, solved)[case]
    proc = cli(*args)
    assert proc.returncode != 0, proc.stdout
    assert "Traceback" not in proc.stderr
    lines = proc.stderr.splitlines()
    assert len(lines) == 1, proc.stderr
    assert lines[0].startswith("crabster-plan: error: "), lines[0]
    for needle in needles:
        assert needle in lines[0], (needle, lines[0])
    assert not (tmp_path / "out" / "retimed.csv").exists()


# ---- (d) benchmark smoke run (never asserts speed) -----------------------------------------------------------
def test_bench_retime_quick_smoke(tmp_path):
    from crabster_plan.bench.retime import bench_retime

    path = bench_retime(tmp_path, SimpleNamespace(repeats=1, quick=True))
    assert path == tmp_path / "bench_retime.md"
    md = path.read_text(encoding="utf-8")
    summary = md.split("## Summary (machine-readable)", 1)[1]
    values = {m.group(1): float(m.group(2))
              for m in re.finditer(r"^\| (\w+) \| ([-+0-9.eE]+|nan|inf) \|$", summary, re.MULTILINE)}
    for key in ("ours_ms", "stock_parameterization_ms", "reference_vel_acc_ms", "speedup_vs_stock_parameterization",
                "duration_ours_s", "duration_stock_s", "duration_rel_diff", "torque_ratio_stock_spline",
                "torque_ratio_ours_check"):
        assert key in values and math.isfinite(values[key]), key
    assert values["gridpoints"] == 300
    assert values["ours_ms"] > 0 and values["stock_parameterization_ms"] > 0
    assert values["duration_ours_s"] > 0 and values["duration_rel_diff"] < 1e-2
    assert values["ours_valid"] == 1
    # the fair baselines impose the same rows: the same grid profile as the stock callback's, to roundoff
    for key in ("duration_fast_callback_s", "duration_vectorised_s"):
        assert values[key] == pytest.approx(values["duration_stock_s"], rel=1e-9), key
    assert values["duration_rel_diff_vectorised"] < 1e-6
    # toppra's spline through the grid leaves the limit between the points; ours is checked there
    assert values["torque_ratio_vectorised_spline"] > 1.01 and values["torque_ratio_ours_fine"] <= 1 + 1e-3
    for key in ("speedup_stock_vs_ours", "speedup_fast_vs_ours", "speedup_vec_vs_ours", "speedup_vec_vs_ours_env"):
        assert math.isfinite(values[key]) and values[key] > 0, key
    for section in ("## Machine", "toppra", "load average", "## Targets", "## Timings", "## Durations"):
        assert section in md
