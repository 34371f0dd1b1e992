"""Smoke tests of ``crabster-plan bench torque`` and ``bench solve`` in quick mode: they run and write complete,
parseable tables.

Speed is never asserted (the machine is shared); only that every robot and quadrature has a row of positive
numbers and that the target lines are there.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from crabster_plan.bench.core import BASELINE_STRIPS, QUADRATURES, RECOMMENDED_LABEL, Settings, run_bench
from crabster_plan.plan.problem import load_problem

ROBOT_NAMES = ("scara_paper", "cr6000_rear_leg", "cr6000_forward_leg")


def _section_rows(text: str, heading: str) -> list[list[str]]:
    """Cells of the data rows of the first table under ``## heading...``."""
    lines = text.splitlines()
    start = next(i for i, line in enumerate(lines) if line.startswith(f"## {heading}"))
    rows = []
    for line in lines[start + 1:]:
        if line.startswith("## "):
            break
        if line.startswith("|") and not line.startswith("|---"):
            rows.append([c.strip() for c in line.strip().strip("|").split("|")])
    return rows[1:]  # without the header


def _positive(cell: str) -> float:
    value = float(cell)
    assert value > 0, cell
    return value


def test_bench_torque_quick(tmp_path):
    path = run_bench("torque", tmp_path, repeats=1, quick=True)
    assert path == tmp_path / "bench_torque.md"
    text = path.read_text(encoding="utf-8")

    rows = _section_rows(text, "D(q, qd)")
    found = {(r[0], r[2].split()[0]) for r in rows}
    quick = Settings.make(1, quick=True).quadratures
    assert quick == tuple(q for q in QUADRATURES if f"{q[0]}-{q[1]}" == RECOMMENDED_LABEL)  # the full run has all
    for robot in ROBOT_NAMES:
        for method, n in quick:
            assert (robot, f"{method}-{n}") in found
    assert len(rows) == len(ROBOT_NAMES) * len(quick)
    for r in rows:
        assert len(r) == 15  # ... and the speed-ups against the loop and the vectorised numpy
        for cell in (r[1], *r[3:]):
            _positive(cell)
    assert sum(RECOMMENDED_LABEL in r[2] and "(recommended)" in r[2] for r in rows) == len(ROBOT_NAMES)

    base = _section_rows(text, "Baseline")
    assert {(r[0], int(r[2])) for r in base} == {(rb, s) for rb in ROBOT_NAMES for s in BASELINE_STRIPS}
    for r in base:
        for cell in r[1:]:
            _positive(cell)
        assert r[3] == r[5]  # the vectorised baseline integrates the same strips: the same error

    builds = _section_rows(text, "Build time")
    assert {r[0] for r in builds} == set(ROBOT_NAMES[:1])  # a quick run builds the smallest robot only
    for r in builds:
        for cell in r[2:]:
            _positive(cell)

    for key in ("cpu count", "python", "casadi", "numpy", "date"):
        assert f"| {key} |" in text
    targets = [line for line in text.splitlines() if line.startswith(("- **PASS**", "- **FAIL**"))]
    assert len(targets) == 4  # D batched, single call, accuracy, inverse dynamics
    acc = _section_rows(text, "Accuracy")
    rec = [r for r in acc if RECOMMENDED_LABEL in r[1]]
    assert {(r[0], r[2]) for r in rec} == {(rb, f) for rb in ROBOT_NAMES for f in ("still", "current")}
    assert {r[3] for r in rec} == {"tau_drag", "tau_lift", "tau_fluid"}  # no lift row for the all-circle SCARA
    for r in acc:
        assert float(r[4]) >= float(r[5]) >= 0.0  # worst >= 99.9th percentile
    dyn = _section_rows(text, "Inverse dynamics")
    assert any("inverse_dynamics" in r[0] and "gauss-10" in r[0] for r in dyn)
    for r in dyn:
        _positive(r[-1])


def test_unknown_benchmark_is_rejected(tmp_path):

    with pytest.raises(ValueError, match="torque, solve, retime, stroke, cli"):
        run_bench("nope", tmp_path)


def test_bench_solve_quick(tmp_path):
    from crabster_plan.bench.core import SCALING_INTERVALS_QUICK

    path = run_bench("solve", tmp_path, repeats=1, quick=True)
    assert path == tmp_path / "bench_solve.md"
    text = path.read_text(encoding="utf-8")

    targets = [line for line in text.splitlines() if line.startswith(("- **PASS**", "- **FAIL**"))]
    assert len(targets) == 6  # rear, cold build, cached build, scaling, baseline ratio, same optimum
    assert "- **n/a** 6-DOF forward leg" in text  # a quick run leaves it out
    # the two formulations reach the same optimum: a property of the problem, not a speed
    assert targets[-1].startswith("- **PASS**"), targets[-1]

    solves = _section_rows(text, "Solve time")
    assert [r[0].split()[0] for r in solves] == ["rear_leg_swing"]
    for r in solves:
        assert r[-1] == "Solve_Succeeded"
        for cell in r[1:-2]:
            if " to " not in cell:
                _positive(cell)

    scaling = _section_rows(text, "Scaling")
    assert [int(r[0]) for r in scaling] == list(SCALING_INTERVALS_QUICK)
    for r in scaling:
        assert r[-1] == "Solve_Succeeded"
        for i in (3, 5, 6, 7, 8, 9, 10):
            _positive(r[i])

    builds = _section_rows(text, "Model build")
    assert builds[0][0] == "rear_leg_swing"
    for i in (3, 4, 6, 7):  # column 5, the background -O1 build, is "off" in quick runs
        _positive(builds[0][i])

    base = _section_rows(text, "Baseline")
    assert len(base) == 2 and base[1][0].startswith("baseline")
    for r in base:
        assert r[-1] == "Solve_Succeeded"
        for cell in r[1:9]:
            _positive(cell)
    drag_ours, drag_base = float(base[0][7]), float(base[1][7])
    assert abs(drag_ours - drag_base) <= 0.01 * drag_ours

    for key in ("cpu count", "python", "casadi", "numpy", "date", "load average"):
        assert f"| {key}" in text


def test_bench_cli_quick_times_whole_processes(tmp_path):
    """The quick run times the quick cases as whole processes; each run's phases partition its wall time (the
    phases are cut at the progress lines, the first one at start-up), and the table has their medians."""
    from crabster_plan.bench.cli import CASES, run_once

    validate = next(c for c in CASES if c.name == "validate")
    run = run_once(validate, tmp_path / "cache", tmp_path / "out")
    assert run.returncode == 0, run.tail
    assert list(run.phases) == ["whole run (no progress lines)"]  # validate prints its result on stdout only
    assert sum(run.phases.values()) == pytest.approx(run.seconds, rel=1e-12)
    solve = next(c for c in CASES if c.args[0] == "solve" and "rear" in c.args[1])
    bad = dataclasses.replace(solve, args=("solve", "problems/no_such_file.yaml", "-o", str(tmp_path / "o")))
    failed = run_once(bad, tmp_path / "cache", tmp_path / "o")
    assert failed.returncode == 2 and "no_such_file.yaml" in failed.tail
    # a command with progress lines: start-up, then one phase per line, together the whole run
    stroke = next(c for c in CASES if c.args[0] == "stroke")
    bad_stroke = dataclasses.replace(stroke, args=("stroke", "problems/rear_leg_swing.yaml", "-o", str(tmp_path / "s")))
    r = run_once(bad_stroke, tmp_path / "cache", tmp_path / "s")
    assert r.returncode == 2 and "start-up" in r.phases
    assert sum(r.phases.values()) == pytest.approx(r.seconds, rel=1e-12)

    path = run_bench("cli", tmp_path, repeats=1, quick=True)
    text = path.read_text(encoding="utf-8")
    rows = _section_rows(text, "Times")
    assert [r[0] for r in rows] == [c.name for c in CASES if c.quick]
    for r in rows:
        median = _positive(r[2])
        lo, hi = (float(x) for x in r[3].split(" to "))
        assert lo <= median <= hi
        assert r[4] == ""  # no cold runs in a quick run
    assert "## Failed commands" not in text
    targets = [line for line in text.splitlines() if line.startswith(("- **PASS**", "- **FAIL**"))]
    assert len(targets) == len(rows)


def test_bench_cli_stops_the_background_build_of_a_cold_run(tmp_path):
    import shutil
    import subprocess

    from crabster_plan.bench.cli import settle

    if shutil.which("pkill") is None:
        pytest.skip("needs pkill")
    cache = tmp_path / "cold0"
    cache.mkdir()
    # a stand-in for the detached upgrade: a shell whose command line names the cache folder, its marker
    # holding its process id as compiled._spawn_upgrade writes it
    proc = subprocess.Popen(["sh", "-c", f'sleep 60; echo "{cache}"'], start_new_session=True)
    (cache / "stage_x.building").write_text(str(proc.pid))
    settle(cache, kill=True, timeout=20)
    assert proc.wait(timeout=10) != 0  # killed, not finished
    assert not any(cache.glob("*.building"))


def test_bench_cli_phase_keys_fold_progress_inside_a_phase():
    from crabster_plan.bench.cli import _phase_key

    assert _phase_key("rear_leg_swing: verifying (re-simulating with the exact model)") == "verifying"
    assert _phase_key("four_legs_surge: IPOPT iteration   75, objective 1.37436") is None  # inside "solving"
    bars = ["[##......................]  1/13  endurance from 0°  20.2 s",
            "[####....................]  2/13  sweep from 0°  22.8 s"]
    assert {_phase_key(b) for b in bars} == {"the study's parts"}
    assert _phase_key("postures: writing the tables and figures") == "writing the tables and figures"


def test_competent_baseline_reaches_the_straightforward_optimum():
    """Implicit dynamics with mapped SX functions and explicit M^-1 dynamics in Opti are two transcriptions of the
    same discrete problem (compressed Hermite-Simpson, the same objective and bounds): the same optimum."""
    from crabster_plan.bench.core import REAR_PROBLEM, _competent_baseline, _opti_baseline, _problem_path

    problem = load_problem(_problem_path(REAR_PROBLEM), intervals=12)
    naive = _opti_baseline(problem)
    sol = naive["opti"].solve()
    competent = _competent_baseline(problem)
    res = competent["solver"](**competent["args"])
    assert competent["solver"].stats()["success"]
    n, N = problem.n, problem.intervals
    Q = np.asarray(res["x"]).ravel()[:n * (N + 1)].reshape(N + 1, n).T
    np.testing.assert_allclose(Q, sol.value(naive["X"])[:n], atol=1e-7)
    objective, drag, effort = (float(v) for v in competent["terms"](res["x"]))
    assert drag == pytest.approx(sol.value(naive["drag"]), rel=1e-7)
    assert effort == pytest.approx(sol.value(naive["effort"]), rel=1e-7)
    assert objective == pytest.approx(sol.value(naive["objective"]), rel=1e-8)


def test_the_gait_digest_sees_every_bit():
    """The gait benchmark's repeatability check: equal numbers give equal digests; one ulp in one joint angle of one
    leg, or a leg's numbers under another leg's name, give another."""
    from types import SimpleNamespace

    from crabster_plan.bench.gait import digest

    rng = np.random.default_rng(0)

    def sol(q):
        return SimpleNamespace(pose=np.ones((6, 5)), pose_rate=np.zeros((6, 5)), pose_acc=np.zeros((6, 5)),
                               forces=np.ones((3, 2, 5)), feet=np.zeros((3, 2, 5)), period=6.0, objective=1.25,
                               q=q, qd={k: v * 0 for k, v in q.items()}, qdd={k: v * 0 for k, v in q.items()})

    q = {"a": rng.normal(size=(4, 5)), "b": rng.normal(size=(4, 5))}
    ref = digest(sol(q))
    assert digest(sol({k: v.copy() for k, v in q.items()})) == ref
    nudged = {k: v.copy() for k, v in q.items()}
    nudged["b"][2, 3] = np.nextafter(nudged["b"][2, 3], np.inf)
    assert digest(sol(nudged)) != ref
    assert digest(sol({"a": q["b"], "b": q["a"]})) != ref
