"""Hostile input: every bad file, key or argument ends with ONE line on stderr naming it and what was expected,
exit code 2, no traceback and nothing written (issue 12, "Bad input that crashes, hangs or lies").

No test solves anything: every check must fire before the first solve. The problems are tiny variants of the
shipped files written to a temporary folder (robot paths made absolute); the robot files are read, not built.
"""

from __future__ import annotations

import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

from crabster_plan.cli import main
from crabster_plan.io.errors import InputError

ROOT = Path(__file__).resolve().parents[1]
PROBLEMS = ROOT / "problems"
ROBOTS = PROBLEMS / "robots"
REAR_ROBOT = ROBOTS / "cr6000_rear_leg.yaml"
PLAN = PROBLEMS / "rear_leg_swing.yaml"
STROKE = PROBLEMS / "stroke_rear_leg.yaml"
HOVER = PROBLEMS / "stroke_four_legs_hover.yaml"

# A two-joint arm: position and torque limits, NO speed limit and no actuator (no-load speed).
ARM = """\
name: tiny_arm
legs:
  - name: arm
    joints:
      - name: j1
        dh: {a_m: 0.3}
        link:
          segments:
            - {from_m: [-0.3, 0, 0], to_m: [0, 0, 0], section: {shape: circle, diameter_m: 0.05}}
        limits: {lower_deg: -60, upper_deg: 60, torque_N_m: 50}
      - name: j2
        dh: {a_m: 0.3}
        link:
          segments:
            - {from_m: [-0.3, 0, 0], to_m: [0, 0, 0], section: {shape: circle, diameter_m: 0.05}}
        limits: {lower_deg: -60, upper_deg: 60, torque_N_m: 50}
"""


def run(capsys, *argv: str) -> tuple[int, str, str]:
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def assert_one_line(code: int, err: str, *patterns: str) -> str:
    """Exit 2, exactly one line on stderr, no traceback; the line matches every regex in ``patterns``."""
    assert code == 2, err
    assert "Traceback" not in err
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    line = lines[0]
    assert line.startswith("crabster-plan: error: "), line
    for p in patterns:
        assert re.search(p, line), f"{p!r} not in {line!r}"
    return line


def variant(folder: Path, source: Path, name: str, *edits: tuple[str, str]) -> Path:
    """A copy of ``source`` with its robot path made absolute and each (old, new) text replaced once."""
    text = source.read_text(encoding="utf-8")
    text = re.sub(r"^robot: (\S+)", lambda m: f"robot: {source.parent / m.group(1)}", text, flags=re.M)
    for old, new in edits:
        assert old in text, old
        text = text.replace(old, new, 1)
    path = folder / name
    path.write_text(text, encoding="utf-8")
    return path


@pytest.fixture
def arm(tmp_path) -> Path:
    p = tmp_path / "arm.yaml"
    p.write_text(ARM, encoding="utf-8")
    return p


# ---- YAML reading: duplicate keys, 1e-4, still the safe loader ------------------------------------------------
def test_duplicate_key_names_key_and_both_lines(tmp_path, capsys):
    p = variant(tmp_path, PLAN, "dup.yaml", ("  rest_to_rest: true\n", "  rest_to_rest: true\n  rest_to_rest: false\n"))
    code, _, err = run(capsys, "validate", p)
    line = assert_one_line(code, err, re.escape(str(p)), r"task\.rest_to_rest: duplicate key at lines \d+ and \d+")
    first, second = map(int, re.findall(r"lines (\d+) and (\d+)", line)[0])
    lines = p.read_text(encoding="utf-8").splitlines()
    assert "rest_to_rest" in lines[first - 1] and "rest_to_rest" in lines[second - 1] and second == first + 1


@pytest.mark.parametrize("text", ["1e-4", "1E-4", "1e+3", ".5e-2", "5E2"])
def test_exponent_without_dot_is_a_number(tmp_path, capsys, text):
    p = variant(tmp_path, PLAN, "exp.yaml", ("weight: 1.0e-4", f"weight: {text}"))
    code, out, err = run(capsys, "validate", p)
    assert code == 0, err
    assert f"{float(text):g}*effort" in out


def test_still_the_safe_loader(tmp_path, capsys):
    p = variant(tmp_path, PLAN, "unsafe.yaml", ("name: rear_leg_swing", "name: !!python/object/apply:os.getcwd []"))
    assert_one_line(*run(capsys, "validate", p)[::2], re.escape(str(p)), "invalid YAML")


def test_deeply_nested_yaml_is_refused_at_once(tmp_path, capsys):
    p = tmp_path / "deep.yaml"
    p.write_text("name: " + "[" * 5000 + "]" * 5000 + "\n", encoding="utf-8")
    assert_one_line(*run(capsys, "validate", p)[::2], re.escape(str(p)), "nested at most 64 levels deep")


def test_nested_aliases_do_not_blow_up(tmp_path, capsys):
    """Nine levels of nine aliases (a 'billion laughs'): read in linear time, then refused as a problem file."""
    lines = ['l0: &l0 ["lol", "lol", "lol"]'] + [f"l{i}: &l{i} [{', '.join([f'*l{i - 1}'] * 9)}]" for i in range(1, 10)]
    p = tmp_path / "laughs.yaml"
    p.write_text("\n".join(lines) + "\n", encoding="utf-8")
    assert_one_line(*run(capsys, "validate", p)[::2], re.escape(str(p)), r"name: required key is missing|unknown key")


# ---- unknown keys named with a suggestion, also where a required key is missing ----------------------------------
def test_misspelt_required_key_is_named_as_unknown(tmp_path, capsys):
    p = variant(tmp_path, PLAN, "typo.yaml", ("duration_s: 2.0", "duraton_s: 2.0"))
    assert_one_line(*run(capsys, "validate", p)[::2], re.escape(str(p)),
                    r"task\.duraton_s: unknown key \(did you mean 'duration_s'\?\)")


def test_misspelt_required_robot_key_is_named_as_unknown(tmp_path, capsys):
    robots = tmp_path / "robots"
    shutil.copytree(ROBOTS, robots)
    whole = robots / "cr6000.yaml"
    whole.write_text(whole.read_text(encoding="utf-8").replace("  mass_kg: 265.0", "  mass_kgg: 265.0", 1),
                     encoding="utf-8")
    stroke = variant(tmp_path, HOVER, "hover.yaml", ("robot: ", "robot: "))
    stroke.write_text(re.sub(r"^robot: .*$", f"robot: {whole}", stroke.read_text(encoding="utf-8"), flags=re.M),
                      encoding="utf-8")
    assert_one_line(*run(capsys, "validate", stroke)[::2], re.escape(str(whole)),
                    r"body\.mass_kgg: unknown key \(did you mean 'mass_kg'\?\)")


# ---- IPOPT options checked at validation ------------------------------------------------------------------------
@pytest.mark.parametrize(("option", "expected"), [
    ("max_itr: 500", r"solver\.ipopt\.max_itr: unknown IPOPT option \(did you mean 'max_iter'\?\)"),
    ("max_iter: lots", r"solver\.ipopt\.max_iter: expected an integer, got the string 'lots'"),
    ("max_iter: 2.5", r"solver\.ipopt\.max_iter: expected an integer, got 2\.5"),
    ("tol: fine", r"solver\.ipopt\.tol: expected a number, got the string 'fine'"),
    ("tol: -1.0", r"solver\.ipopt\.tol: expected a number > 0, got -1"),
    ("linear_solver: mumsp", r"solver\.ipopt\.linear_solver: expected one of .*mumps.*\(did you mean 'mumps'\?\)"),
    ("print_level: 99", r"solver\.ipopt\.print_level: expected an integer >= 0 and <= 12, got 99"),
])
def test_ipopt_options_checked_against_ipopt(tmp_path, capsys, option, expected):
    p = variant(tmp_path, PLAN, "ipopt.yaml", ("max_iter: 500", option))
    assert_one_line(*run(capsys, "validate", p)[::2], re.escape(str(p)), expected)


def test_linear_solver_not_in_this_build(tmp_path, capsys):
    """A valid setting IPOPT cannot load (ma27 without the HSL library) fails at validation, not at the solve."""
    from crabster_plan.ocp.ipopt import _ipopt_output

    if _ipopt_output({"linear_solver": "ma27"}, solve=True)[0] is None:
        pytest.skip("this IPOPT has MA27")
    p = variant(tmp_path, PLAN, "ma27.yaml", ("max_iter: 500", "linear_solver: ma27"))
    assert_one_line(*run(capsys, "validate", p)[::2],
                    r"solver\.ipopt\.linear_solver: IPOPT cannot load the linear solver 'ma27' \(not in this build\)")


def test_ipopt_options_checked_in_stroke_files(tmp_path, capsys):
    p = variant(tmp_path, STROKE, "stroke.yaml")
    p.write_text(p.read_text(encoding="utf-8") + "solver: {ipopt: {mu_strategy: adaptiv}}\n", encoding="utf-8")
    assert_one_line(*run(capsys, "validate", p)[::2], r"solver\.ipopt\.mu_strategy: expected one of .*adaptive")


def test_valid_ipopt_options_pass(tmp_path, capsys):
    p = variant(tmp_path, PLAN, "ipopt_ok.yaml", ("max_iter: 500", "max_iter: 500, tol: 1, mu_strategy: monotone, "
                                                  "mehrotra_algorithm: no"))
    code, out, err = run(capsys, "validate", p)
    assert code == 0, err
    from crabster_plan.plan.problem import load_problem

    assert load_problem(p).ipopt == {"max_iter": 500, "tol": 1.0, "mu_strategy": "monotone",
                                     "mehrotra_algorithm": "no"}


# ---- size caps before allocation ---------------------------------------------------------------------------------
@pytest.mark.parametrize(("edit", "expected"), [
    (("intervals: 50", "intervals: 5000"), r"transcription\.intervals: expected an integer from 2 to 1000 "
                                           r"\(larger grids need many GB of memory\), got 5000"),
    (("intervals: 50", "intervals: 100000"), r"transcription\.intervals: .*got 100000"),
    (("weight: 1.0}", "weight: 1.0e+300}"), r"objective\[0\]\.weight: expected a number <= 1e\+06 .*got 1e\+300"),
    (("duration_s: 2.0", "duration_s: 1.0e+12"), r"task\.duration_s: expected a number <= 3600"),
    (("hermite_simpson, intervals: 50", "radau, degree: 40, intervals: 50"),
     r"transcription\.degree: expected an integer from 1 to 9"),
    (("samples_per_interval: 8", "samples_per_interval: 100000"), r"verify\.samples_per_interval: .*got 100000"),
    (("smoothing_eps_m_s: 0.01", "smoothing_eps_m_s: 0.01\n  quadrature: {method: gauss, n: 100000}"),
     r"solver\.quadrature\.n: expected an integer from 1 to 200"),
])
def test_size_caps_in_problem_files(tmp_path, capsys, edit, expected):
    p = variant(tmp_path, PLAN, "big.yaml", edit)
    assert_one_line(*run(capsys, "validate", p)[::2], re.escape(str(p)), expected)


def test_joints_times_intervals_cap(tmp_path, capsys):
    p = variant(tmp_path, HOVER, "hover_big.yaml")
    text = re.sub(r"intervals: \d+", "intervals: 800", p.read_text(encoding="utf-8"))
    p.write_text(text, encoding="utf-8")
    assert_one_line(*run(capsys, "validate", p)[::2], r"transcription\.intervals: expected joints x intervals <= 8000 "
                    r"\(.*16 x 800 would need about 5\.12 GB\)")


def test_number_of_states_cap(tmp_path, capsys):
    joint = yaml.safe_load(ARM)["legs"][0]["joints"][0]
    robot = {"name": "centipede", "legs": [{"name": "long", "joints": [dict(joint, name=f"j{i}") for i in range(40)]}]}
    (tmp_path / "centipede.yaml").write_text(yaml.safe_dump(robot), encoding="utf-8")
    problem = {"name": "long", "robot": "centipede.yaml",
               "task": {"start": {"q_deg": [0] * 40}, "goal": {"q_deg": [10] * 40}, "duration_s": 1.0},
               "objective": [{"term": "effort"}]}
    p = tmp_path / "long.yaml"
    p.write_text(yaml.safe_dump(problem), encoding="utf-8")
    assert_one_line(*run(capsys, "validate", p)[::2], re.escape(str(p)),
                    r"leg: expected at most 32 joints in one problem \(64 states\), got 40")


def test_torque_quadrature_points_cap(capsys):
    assert_one_line(*run(capsys, "torque", REAR_ROBOT, "--q", "0,0,0,0", "--qd", "0,0,0,0", "-n", "100000")[::2],
                    r"-n: expected an integer from 1 to 200 \(strips or Gauss points per segment\), got 100000")


def test_retime_gridpoints_cap_does_not_hang(tmp_path, arm):
    (tmp_path / "path.csv").write_text("q1,q2\n0,0\n10,20\n", encoding="utf-8")
    out = tmp_path / "out"
    proc = subprocess.run([sys.executable, "-m", "crabster_plan", "retime", str(tmp_path / "path.csv"), "--robot",
                           str(arm), "--gridpoints", "10000000", "-o", str(out)],
                          capture_output=True, text=True, timeout=120, cwd=tmp_path)
    assert_one_line(proc.returncode, proc.stderr, r"--gridpoints: expected an integer from 10 to 20000 .*got 10000000")
    assert not out.exists()


def test_solve_gridpoints_cap(tmp_path, capsys):
    out = tmp_path / "out"
    assert_one_line(*run(capsys, "solve", PLAN, "-o", out, "--gridpoints", "0")[::2],
                    r"--gridpoints: expected an integer from 10 to 20000, got 0")
    assert not out.exists()


# ---- files that are directories or not UTF-8 text -----------------------------------------------------------------
@pytest.fixture
def binary(tmp_path) -> Path:
    p = tmp_path / "binary.yaml"
    p.write_bytes(b"name: \xff\xfe\x00\x01\n")
    return p


@pytest.mark.parametrize("kind", ["directory", "binary"])
def test_problem_file_that_is_not_text(tmp_path, capsys, binary, kind):
    path = tmp_path if kind == "directory" else binary
    expected = "expected a YAML file, got a directory" if kind == "directory" else \
        r"expected a UTF-8 text YAML file, got byte 0xff at line 1"
    for argv in (["validate", path], ["solve", path, "-o", tmp_path / "out"], ["stroke", path, "-o", tmp_path / "o"]):
        assert_one_line(*run(capsys, *argv)[::2], re.escape(str(path)), expected)
    assert not (tmp_path / "out").exists() and not (tmp_path / "o").exists()


@pytest.mark.parametrize("kind", ["directory", "binary"])
def test_robot_file_that_is_not_text(tmp_path, capsys, binary, kind):
    path = tmp_path if kind == "directory" else binary
    assert_one_line(*run(capsys, "torque", path, "--q", "0", "--qd", "0")[::2], re.escape(str(path)),
                    "directory" if kind == "directory" else "UTF-8")


@pytest.mark.parametrize("kind", ["directory", "binary"])
def test_csv_file_that_is_not_text(tmp_path, capsys, arm, kind):
    path = tmp_path / "sub" if kind == "directory" else tmp_path / "path.csv"
    path.mkdir() if kind == "directory" else path.write_bytes(b"q1,q2\n\xff,\xfe\n")
    expect = r"expected a (path file|states file), got a directory" if kind == "directory" else "UTF-8 text"
    assert_one_line(*run(capsys, "torque", arm, "--states", path)[::2], re.escape(str(path)), expect)
    assert_one_line(*run(capsys, "retime", path, "--robot", arm, "-o", tmp_path / "out")[::2], expect) \
        if kind == "binary" else None
    assert not (tmp_path / "out").exists()


# ---- --intervals overrides go through the file's checks -----------------------------------------------------------
@pytest.mark.parametrize(("value", "expected"), [
    ("0", r"--intervals: expected an integer from 4 to 1000, got 0"),
    ("1", r"--intervals: expected an integer from 4 to 1000, got 1"),
    ("100000", r"--intervals: expected an integer from 4 to 1000 \(larger grids need many GB of memory\)"),
])
def test_stroke_intervals_override_validated(tmp_path, capsys, value, expected):
    out = tmp_path / "out"
    assert_one_line(*run(capsys, "stroke", STROKE, "-o", out, "--intervals", value)[::2], re.escape(str(STROKE)),
                    expected)
    assert not out.exists()


def test_stroke_intervals_override_puts_a_phase_off_the_grid(tmp_path, capsys):
    out = tmp_path / "out"
    assert_one_line(*run(capsys, "stroke", HOVER, "-o", out, "--intervals", "6")[::2], re.escape(str(HOVER)),
                    r"legs\[\d\]\.phase: expected a multiple of 1/6 \(.*from --intervals\), got 0\.25")
    assert not out.exists()


def test_bench_intervals_override_revalidates_the_plan(tmp_path):
    """bench solve re-reads the rear-leg plan at each interval count: a via point off the new grid is an error."""
    from crabster_plan.plan.problem import load_problem

    p = variant(tmp_path, PLAN, "via.yaml", ("  rest_to_rest: true\n", "  rest_to_rest: true\n"
                                             "  via: [{q_deg: [0, 20, -40, 0], time_s: 1.0}]\n"))
    assert load_problem(p, intervals=50).intervals == 50
    with pytest.raises(InputError, match=r"task\.via\[0\]\.time_s: expected an interior knot time .* 3 intervals "
                                         r"from --intervals"):
        load_problem(p, intervals=3)
    with pytest.raises(InputError, match=r"--intervals: expected an integer from 2 to 1000"):
        load_problem(p, intervals=1)


# ---- --warm from another leg ----------------------------------------------------------------------------------------
def test_warm_start_from_another_leg(tmp_path, capsys):
    names = ["hip_yaw", "hip_pitch", "knee", "forearm_roll", "wrist_pitch", "gripper_roll"]
    t = np.linspace(0, 1, 5)
    warm = tmp_path / "forward.npz"
    np.savez(warm, knot_t=t, knot_q=np.zeros((6, 5)), knot_qd=np.zeros((6, 5)), knot_qdd=np.zeros((6, 5)),
             joint_names=np.array(names))
    out = tmp_path / "out"
    assert_one_line(*run(capsys, "solve", PLAN, "-o", out, "--warm", warm)[::2], re.escape(str(warm)),
                    r"expected a warm start of leg rear \(4 joints: hip_yaw, hip_pitch, knee, roll\), got 6 joints")
    assert not out.exists()


def test_warm_start_with_other_joint_names(tmp_path, capsys):
    warm = tmp_path / "renamed.npz"
    z = np.zeros((4, 3))
    np.savez(warm, knot_t=np.arange(3.0), knot_q=z, knot_qd=z, knot_qdd=z, joint_names=np.array(list("abcd")))
    assert_one_line(*run(capsys, "solve", PLAN, "-o", tmp_path / "out", "--warm", warm)[::2],
                    r"--warm .*: expected a warm start of leg rear .*got joints a, b, c, d")


# ---- retime: waypoints outside the joint limits, a joint without a speed limit ---------------------------------------
def test_retime_refuses_waypoints_outside_the_joint_limits(tmp_path, capsys, arm):
    path = tmp_path / "far.csv"
    path.write_text("# degrees\nq1,q2\n0,0\n\n500,20\n30,40\n", encoding="utf-8")
    out = tmp_path / "out"
    assert_one_line(*run(capsys, "retime", path, "--robot", arm, "-o", out)[::2], re.escape(str(path)),
                    r"line 5: joint j1 at 500 deg is outside its limits \[-60, 60\] deg \(waypoint 2\)")
    assert not out.exists()


def test_retime_a_joint_without_a_speed_limit(tmp_path, capsys, arm):
    """No speed limit is +inf: the retime runs, reports no speed ratio, and exits 0 (was a traceback)."""
    path = tmp_path / "path.csv"
    path.write_text("q1,q2\n0,0\n10,20\n30,40\n", encoding="utf-8")
    out = tmp_path / "out"
    code, stdout, err = run(capsys, "retime", path, "--robot", arm, "-o", out, "--gridpoints", "10")
    assert code == 0, err
    assert "Traceback" not in err and "speed n/a (no limit)" in stdout
    assert (out / "retimed.csv").exists() and (out / "retimed.json").exists()


# ---- validate a b c reports every file ------------------------------------------------------------------------------
def test_validate_reports_every_file(tmp_path, capsys, binary):
    typo = variant(tmp_path, PLAN, "typo.yaml", ("duration_s: 2.0", "duraton_s: 2.0"))
    code, out, err = run(capsys, "validate", binary, PLAN, typo)
    assert code == 2 and "Traceback" not in err
    lines = err.strip().splitlines()
    assert len(lines) == 2, err
    assert str(binary) in lines[0] and "UTF-8" in lines[0]
    assert str(typo) in lines[1] and "duraton_s" in lines[1]
    assert f"{PLAN}: ok" in out
    code, out, err = run(capsys, "validate", PLAN, STROKE)
    assert code == 0 and err == ""


# ---- -o naming a file or an unwritable place, refused before any work ------------------------------------------------
COMMANDS = {
    "solve": ["solve", PLAN],
    "retime": ["retime", "{csv}", "--robot", "{arm}"],
    "stroke": ["stroke", STROKE],
    "compare": ["compare", PLAN],
    "postures": ["postures", PROBLEMS / "scara_paper.yaml"],
    "bench": ["bench", "torque", "--quick"],
}


@pytest.mark.parametrize("place", ["file", "under_a_file"])
@pytest.mark.parametrize("command", sorted(COMMANDS))
def test_output_place_checked_before_any_work(tmp_path, capsys, arm, command, place):
    csv_path = tmp_path / "path.csv"
    csv_path.write_text("q1,q2\n0,0\n10,20\n", encoding="utf-8")
    existing = tmp_path / "taken.txt"
    existing.write_text("keep me\n", encoding="utf-8")
    out = existing if place == "file" else existing / "sub"
    argv = [str(a).format(csv=csv_path, arm=arm) for a in COMMANDS[command]]
    expected = "expected an output folder, got an existing file" if place == "file" else \
        r"expected an output folder, but .*taken\.txt is a file"
    assert_one_line(*run(capsys, *argv, "-o", out)[::2], re.escape(f"-o {out}"), expected)
    assert existing.read_text(encoding="utf-8") == "keep me\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(["arm.yaml", "path.csv", "taken.txt"])


# ---- a problem of another kind given to a command -----------------------------------------------------------------
@pytest.mark.parametrize(("argv", "file", "expected"), [
    (["solve", STROKE], STROKE, r"kind: expected a planning problem .*got kind: stroke; run it with crabster-plan "
                                r"stroke"),
    (["compare", PROBLEMS / "scara_paper.yaml"], PROBLEMS / "scara_paper.yaml", r"kind: .*crabster-plan postures"),
    (["stroke", PLAN], PLAN, r"kind: expected a stroke problem .*run it with crabster-plan solve"),
])
def test_problem_of_another_kind(tmp_path, capsys, argv, file, expected):
    out = tmp_path / "out"
    assert_one_line(*run(capsys, *argv, "-o", out)[::2], re.escape(str(file)), expected)
    assert not out.exists()


def test_compare_needs_a_fixed_duration(tmp_path, capsys):
    p = variant(tmp_path, PLAN, "free.yaml", ("duration_s: 2.0", "duration: {min_s: 1.0, max_s: 3.0}"))
    out = tmp_path / "out"
    assert_one_line(*run(capsys, "compare", PLAN, p, "-o", out)[::2], re.escape(str(p)),
                    r"task\.duration: compare needs a fixed duration")
    assert not out.exists()


def test_cache_folder_that_cannot_be_a_folder(tmp_path, capsys, monkeypatch):
    """CRABSTER_PLAN_CACHE under a file: one line naming the variable, not a traceback from inside gcc's setup."""
    blocker = tmp_path / "a_file"
    blocker.write_text("x", encoding="utf-8")
    monkeypatch.setenv("CRABSTER_PLAN_CACHE", str(blocker / "cache"))
    monkeypatch.delenv("CRABSTER_PLAN_NO_COMPILE", raising=False)
    capsys.readouterr()
    code = main(["torque", str(ROOT / "problems" / "robots" / "scara_paper.yaml"), "--q", "0,0,0", "--qd", "1,2,3",
                 "-n", "7"])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1, err
    assert "CRABSTER_PLAN_CACHE" in err[0] and "writable folder" in err[0]
