"""The ``torque`` subcommand: results on the paper's SCARA, batch states, currents, and one-line errors."""

from __future__ import annotations

import csv
import io
import json
import math
import os
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from crabster_plan.cli import main

ROOT = Path(__file__).resolve().parents[1]
SCARA = str(ROOT / "problems" / "robots" / "scara_paper.yaml")
CR6000 = str(ROOT / "problems" / "robots" / "cr6000.yaml")
KEYS = ("tau_drag", "tau_lift", "tau_fluid", "D", "force_body", "moment_body")
ONE_RAD_S_IN_DEG_S = "57.29577951308232"

# SCARA of the paper (three unit links along x at q = 0, rho C_D d = 1), qd = (1, 0, 0) rad/s: the whole arm
# turns rigidly, a point at distance x from joint 1 moves at x in +y, drag per length -x^2/2 in y, so
# tau_i = -1/2 int_{i-1}^{3} (x - (i-1)) x^2 dx = -81/8, -17/3, -43/24.
TAU_UNIT_QD1 = (-81 / 8, -17 / 3, -43 / 24)
FORCE_UNIT_QD1 = (0.0, -0.5 * 27 / 3, 0.0)  # -1/2 int_0^3 x^2 dx
MOMENT_UNIT_QD1 = (0.0, 0.0, -81 / 8)  # -1/2 int_0^3 x^3 dx, about the body origin (= joint 1)


def run_json(capsys, *args: str):
    capsys.readouterr()
    assert main(["torque", *args, "--json"]) == 0
    out = capsys.readouterr()
    assert out.err == ""
    return json.loads(out.out)


def approx(values, rel=1e-9, abs=1e-12):  # noqa: A002
    return pytest.approx(list(values), rel=rel, abs=abs)


# --------------------------------------------------------------------------------------------------------
# single states
# --------------------------------------------------------------------------------------------------------

def test_scara_unit_qd1_in_degrees(capsys):
    res = run_json(capsys, SCARA, "--q", "0,0,0", "--qd", f"{ONE_RAD_S_IN_DEG_S},0,0")
    assert set(res) == set(KEYS)
    assert res["tau_fluid"] == approx(TAU_UNIT_QD1)
    assert res["tau_drag"] == approx(TAU_UNIT_QD1)
    assert res["tau_lift"] == approx((0.0, 0.0, 0.0))
    assert res["D"] == approx(-t for t in TAU_UNIT_QD1)
    assert res["force_body"] == approx(FORCE_UNIT_QD1)
    assert res["moment_body"] == approx(MOMENT_UNIT_QD1)


def test_scara_unit_qd1_in_radians(capsys):
    deg = run_json(capsys, SCARA, "--q", "0,0,0", "--qd", f"{ONE_RAD_S_IN_DEG_S},0,0")
    rad = run_json(capsys, SCARA, "--rad", "--q", "0,0,0", "--qd", "1,0,0")
    assert rad["tau_fluid"] == approx(TAU_UNIT_QD1)
    assert rad["D"] == approx(-t for t in TAU_UNIT_QD1)
    for k in KEYS:
        assert rad[k] == approx(deg[k]), k


def test_q_in_degrees_is_converted(capsys):
    # a rigid 90 deg turn of the whole arm rotates the body-frame force and leaves the joint torques alone
    res = run_json(capsys, SCARA, "--q", "90,0,0", "--qd", f"{ONE_RAD_S_IN_DEG_S},0,0")
    assert res["tau_fluid"] == approx(TAU_UNIT_QD1)
    assert res["force_body"] == approx((-FORCE_UNIT_QD1[1], 0.0, 0.0))
    assert res["moment_body"] == approx(MOMENT_UNIT_QD1)


def test_text_output(capsys):
    assert main(["torque", SCARA, "--q", "0,0,0", "--qd", f"{ONE_RAD_S_IN_DEG_S},0,0"]) == 0
    out = capsys.readouterr().out
    assert "scara_paper / arm" in out
    lines = {line.split()[0]: line.split()[1:] for line in out.splitlines() if line.strip()}
    for name, tau in zip(("q1", "q2", "q3"), TAU_UNIT_QD1, strict=True):
        drag, lift, fluid, D = map(float, lines[name])
        assert fluid == pytest.approx(tau, rel=1e-5)
        assert drag == pytest.approx(tau, rel=1e-5)
        assert lift == 0.0
        assert pytest.approx(-tau, rel=1e-5) == D
    assert "-10.125" in out
    assert "-4.5" in out  # force_body y


# --------------------------------------------------------------------------------------------------------
# batches of states
# --------------------------------------------------------------------------------------------------------

STATES = [  # q1 q2 q3 [deg], qd1 qd2 qd3 [deg/s]
    (0.0, 0.0, 0.0, float(ONE_RAD_S_IN_DEG_S), 0.0, 0.0),
    (30.0, -45.0, 10.0, 20.0, -10.0, 5.0),
    (0.0, 90.0, -30.0, 0.0, 0.0, 40.0),
]


def write_states(tmp_path: Path, header=("q1", "q2", "q3", "qd1", "qd2", "qd3"), rows=STATES,
                 name="states.csv") -> str:
    path = tmp_path / name
    with path.open("w", newline="") as f:
        w = csv.writer(f)
        w.writerow(header)
        w.writerows(rows)
    return str(path)


def single(capsys, state):
    q = ",".join(repr(v) for v in state[:3])
    qd = ",".join(repr(v) for v in state[3:])
    return run_json(capsys, SCARA, f"--q={q}", f"--qd={qd}")


def test_states_csv_output(tmp_path, capsys):
    states = write_states(tmp_path)
    assert main(["torque", SCARA, "--states", states]) == 0
    out = capsys.readouterr()
    assert out.err == ""
    rows = list(csv.reader(io.StringIO(out.out)))
    header, body = rows[0], rows[1:]
    names = ("q1", "q2", "q3")
    assert header == ([f"{k}_{n}" for k in ("tau_drag", "tau_lift", "tau_fluid", "D") for n in names]
                      + [f"force_body_{a}" for a in "xyz"] + [f"moment_body_{a}" for a in "xyz"])
    assert len(body) == len(STATES)
    for row, state in zip(body, STATES, strict=True):
        ref = single(capsys, state)
        flat = [v for k in KEYS for v in ref[k]]
        assert [float(c) for c in row] == approx(flat, rel=1e-9, abs=1e-12)
    assert [float(c) for c in body[0][6:10]] == approx(TAU_UNIT_QD1 + (-TAU_UNIT_QD1[0],), rel=1e-9)


def test_states_json_output(tmp_path, capsys):
    states = write_states(tmp_path)
    res = run_json(capsys, SCARA, "--states", states)
    assert isinstance(res, list) and len(res) == len(STATES)
    for rec, state in zip(res, STATES, strict=True):
        assert set(rec) == set(KEYS)
        ref = single(capsys, state)
        for k in KEYS:
            assert rec[k] == approx(ref[k]), k
    assert res[0]["tau_fluid"] == approx(TAU_UNIT_QD1)


def test_states_columns_in_any_order(tmp_path, capsys):
    order = (5, 0, 3, 1, 4, 2)
    header = [("q1", "q2", "q3", "qd1", "qd2", "qd3")[i] for i in order]
    rows = [[s[i] for i in order] for s in STATES]
    shuffled = run_json(capsys, SCARA, "--states", write_states(tmp_path, header, rows, "shuffled.csv"))
    plain = run_json(capsys, SCARA, "--states", write_states(tmp_path))
    for a, b in zip(shuffled, plain, strict=True):
        for k in KEYS:
            assert a[k] == approx(b[k]), k


# --------------------------------------------------------------------------------------------------------
# water current
# --------------------------------------------------------------------------------------------------------

@pytest.mark.parametrize("c", [2.0, -1.5])
def test_current_on_a_straight_scara(capsys, c):
    # qd = 0, links along x from 0 to 3, flow (0, c, 0): drag per unit length 1/2 rho C_D d c|c| along y
    res = run_json(capsys, SCARA, "--q", "0,0,0", "--qd", "0,0,0", f"--flow=0,{c!r},0")
    half = 0.5 * c * abs(c)
    assert res["force_body"] == approx((0.0, half * 3.0, 0.0))
    assert res["moment_body"] == approx((0.0, 0.0, half * 4.5))  # int_0^3 x dx
    # joint i carries the links beyond it: int_{i-1}^{3} (x - (i-1)) dx = 9/2, 2, 1/2
    assert res["tau_fluid"] == approx((half * 4.5, half * 2.0, half * 0.5))
    assert res["D"] == approx((-half * 4.5, -half * 2.0, -half * 0.5))


def test_current_changes_the_result(capsys):
    still = run_json(capsys, SCARA, "--q", "0,0,0", "--qd", f"{ONE_RAD_S_IN_DEG_S},0,0")
    moving = run_json(capsys, SCARA, "--q", "0,0,0", "--qd", f"{ONE_RAD_S_IN_DEG_S},0,0",
                      "--flow", "0.5,1,0")
    assert moving["tau_fluid"] != approx(still["tau_fluid"])
    # a current along the links (x) adds no normal flow: nothing changes
    axial = run_json(capsys, SCARA, "--q", "0,0,0", "--qd", f"{ONE_RAD_S_IN_DEG_S},0,0", "--flow", "3,0,0")
    for k in KEYS:
        assert axial[k] == approx(still[k]), k


def test_default_current_comes_from_the_robot_file(tmp_path, capsys):
    data = yaml.safe_load(Path(SCARA).read_text())
    data["fluid"]["current_m_s"] = [0.0, 2.0, 0.0]
    path = tmp_path / "scara_current.yaml"
    path.write_text(yaml.safe_dump(data))
    from_file = run_json(capsys, str(path), "--q", "0,0,0", "--qd", "0,0,0")
    from_option = run_json(capsys, SCARA, "--q", "0,0,0", "--qd", "0,0,0", "--flow", "0,2,0")
    for k in KEYS:
        assert from_file[k] == approx(from_option[k]), k
    assert from_file["force_body"] == approx((0.0, 6.0, 0.0))


def test_negative_first_value_after_option(capsys):
    # "--q -10,0,0" is an ordinary way to write a negative angle; argparse takes "-10,0,0" for an option
    # unless the value is glued on with "=". The CLI should accept both spellings.
    glued = run_json(capsys, SCARA, "--q=-10,0,0", "--qd=-20,0,0")
    spaced = run_json(capsys, SCARA, "--q", "-10,0,0", "--qd", "-20,0,0")
    for k in KEYS:
        assert spaced[k] == approx(glued[k]), k


def test_multi_leg_error_names_the_leg_option(capsys):
    assert main(["torque", CR6000, "--q", "0,0,0,0", "--qd", "0,0,0,0"]) == 2
    err = capsys.readouterr().err
    assert "--leg" in err, err


def test_multi_leg_robot_with_leg(capsys):
    res = run_json(capsys, CR6000, "--leg", "middle_left", "--q", "0,0,0,0", "--qd", "10,0,0,0")
    assert len(res["tau_fluid"]) == 4
    assert res["tau_fluid"][0] < 0  # the water resists the hip-yaw sweep


# --------------------------------------------------------------------------------------------------------
# bad input: one line on stderr, exit code 2, no traceback (real subprocesses)
# --------------------------------------------------------------------------------------------------------

def cli(*args: str) -> subprocess.CompletedProcess:
    env = dict(os.environ, PYTHONWARNINGS="ignore")
    return subprocess.run([sys.executable, "-m", "crabster_plan", "torque", *args], cwd=ROOT, env=env,
                          capture_output=True, text=True, timeout=120)


def assert_one_line_error(proc: subprocess.CompletedProcess, *needles: str) -> str:
    assert proc.returncode == 2, (proc.returncode, proc.stderr)
    assert "Traceback" not in proc.stderr
    lines = proc.stderr.splitlines()
    assert len(lines) == 1, proc.stderr
    assert lines[0].startswith("crabster-plan: error: "), lines[0]
    assert proc.stdout == ""
    for needle in needles:
        assert needle in lines[0], (needle, lines[0])
    return lines[0]


def bad_cases(tmp_path: Path) -> dict[str, tuple[tuple[str, ...], tuple[str, ...]]]:
    data = yaml.safe_load(Path(SCARA).read_text())
    data["legs"][0]["joints"][1]["link"]["segments"][0]["section"]["diameter_m"] = -1.0
    bad_robot = tmp_path / "bad_robot.yaml"
    bad_robot.write_text(yaml.safe_dump(data))
    missing_col = write_states(tmp_path, ("q1", "q2", "q3", "qd1", "qd2"), [s[:5] for s in STATES],
                               "cols.csv")
    bad_cell = write_states(tmp_path, rows=[STATES[0], (1, "abc", 0, 0, 0, 0)], name="cell.csv")
    missing = str(tmp_path / "no_such_robot.yaml")
    q = ("--q", "0,0,0", "--qd", "0,0,0")
    return {
        "missing-file": ((missing, *q), (missing, "file not found")),
        "bad-yaml": ((str(bad_robot), *q),
                     (str(bad_robot), "legs[0].joints[1].link.segments[0].section.diameter_m", "> 0")),
        "q-count": ((SCARA, "--q", "0,0", "--qd", "0,0,0"), ("--q", "3")),
        "qd-not-number": ((SCARA, "--q", "0,0,0", "--qd", "0,x,0"), ("--qd", "'0,x,0'")),
        "current-count": ((SCARA, *q, "--flow", "1,0"), ("--flow",)),
        "states-missing-column": ((SCARA, "--states", missing_col), (missing_col, "qd3")),
        "states-bad-cell": ((SCARA, "--states", bad_cell), (bad_cell, "line 3", "q2", "'abc'")),
        "states-missing-file": ((SCARA, "--states", str(tmp_path / "nope.csv")), ("nope.csv",)),
        "unknown-leg": ((CR6000, "--leg", "middle_centre", "--q", "0,0,0,0", "--qd", "0,0,0,0"),
                        ("cr6000.yaml", "'middle_centre'", "middle_left")),
        "multi-leg-without-leg": ((CR6000, "--q", "0,0,0,0", "--qd", "0,0,0,0"),
                                  ("cr6000.yaml", "legs", "forward_left")),
    }


BAD = ("missing-file", "bad-yaml", "q-count", "qd-not-number", "current-count", "states-missing-column",
       "states-bad-cell", "states-missing-file", "unknown-leg", "multi-leg-without-leg")


@pytest.mark.parametrize("case", BAD)
def test_bad_input_is_one_line_without_traceback(tmp_path, case):
    args, needles = bad_cases(tmp_path)[case]
    assert_one_line_error(cli(*args), *needles)


def test_subprocess_success_sanity():
    proc = cli(SCARA, "--rad", "--q", "0,0,0", "--qd", "1,0,0", "--json")
    assert proc.returncode == 0, proc.stderr
    assert json.loads(proc.stdout)["tau_fluid"] == approx(TAU_UNIT_QD1)
    assert math.isclose(json.loads(proc.stdout)["D"][0], 81 / 8)
