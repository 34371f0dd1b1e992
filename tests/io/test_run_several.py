"""Several problems of one task into one output folder (:func:`crabster_plan.io.atomic.run_several`, behind
``crabster-plan stroke`` and ``gait`` with several problems): every problem is attempted, the summary names the
failures and the first failure is raised after it; nothing is committed when no problem got as far as its folder;
two problems of one name are refused before any work.

The runs here are small functions whose fate is written in the problem's name ("ok..." writes its folder,
"fail..." raises a solver failure), so each case takes milliseconds."""

from __future__ import annotations

import hashlib
from pathlib import Path

import pytest

from crabster_plan.cli import main
from crabster_plan.io.atomic import run_several, write_text_atomic
from crabster_plan.io.errors import InputError, SolveError

ROOT = Path(__file__).resolve().parents[2]


def run_one(path: str, out: str, shown: str) -> str:
    if Path(path).name.startswith("fail"):
        raise SolveError(f"{path}: IPOPT returned Infeasible_Problem_Detected", "Infeasible_Problem_Detected")
    Path(out).mkdir()
    (Path(out) / "shown.txt").write_text(shown)
    return Path(path).name


def summary(runs: list[str], out: Path, command: str, failed: list[str]) -> Path:
    return write_text_atomic(out / "summary.md", "\n".join([command, *runs, "failed:", *failed]) + "\n")


def snapshot(folder: Path) -> dict[str, str]:
    return {str(p.relative_to(folder)): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(folder.rglob("*")) if p.is_file()}


def test_every_problem_is_attempted_and_the_first_failure_raised_after_the_summary(tmp_path):
    out = tmp_path / "runs"
    paths = ["ok_a.yaml", "fail_b.yaml", "ok_c.yaml", "fail_d.yaml"]
    with pytest.raises(SolveError, match="fail_b.yaml"):
        run_several("demo", paths, ["a", "b", "c", "d"], str(out), run_one, summary, intervals=7)
    assert sorted(p.name for p in out.iterdir()) == ["a", "c", "summary.md"]
    assert (out / "summary.md").read_text().splitlines() == [
        f"crabster-plan demo ok_a.yaml fail_b.yaml ok_c.yaml fail_d.yaml -o {out} --intervals 7", "ok_a.yaml",
        "ok_c.yaml", "failed:", "fail_b.yaml: IPOPT returned Infeasible_Problem_Detected",
        "fail_d.yaml: IPOPT returned Infeasible_Problem_Detected"]
    # each run was told the folder it ends up in, not the temporary one it wrote into
    assert (out / "a" / "shown.txt").read_text() == str(out / "a")
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".runs.")]


def test_all_done_returns_the_summary_and_replaces_the_previous_run(tmp_path):
    out = tmp_path / "runs"
    run_several("demo", ["ok_a.yaml", "ok_b.yaml"], ["a", "b"], str(out), run_one, summary)
    assert run_several("demo", ["ok_c.yaml"], ["c"], str(out), run_one, summary) == out / "summary.md"
    assert sorted(p.name for p in out.iterdir()) == ["c", "summary.md"]


def test_no_problem_reaching_its_folder_leaves_the_previous_folder_byte_identical(tmp_path):
    out = tmp_path / "runs"
    run_several("demo", ["ok_a.yaml"], ["a"], str(out), run_one, summary)
    before = snapshot(out)
    with pytest.raises(SolveError, match="fail_x.yaml"):
        run_several("demo", ["fail_x.yaml", "fail_y.yaml"], ["x", "y"], str(out), run_one, summary)
    assert snapshot(out) == before
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".runs.")]


def test_two_problems_of_one_name_are_refused_before_any_work(tmp_path):
    def never(*_):
        raise AssertionError("a problem ran")

    with pytest.raises(InputError, match="distinct names .*'a'"):
        run_several("demo", ["ok_1.yaml", "ok_2.yaml"], ["a", "a"], str(tmp_path / "runs"), never, summary)
    assert not (tmp_path / "runs").exists()


@pytest.mark.parametrize("command, problem", [("stroke", ROOT / "problems" / "stroke_rear_leg.yaml"),
                                              ("gait", ROOT / "tests" / "gait" / "hexapod_tripod.yaml")])
def test_the_commands_refuse_one_problem_twice_with_one_line(capsys, tmp_path, command, problem):
    capsys.readouterr()
    assert main([command, str(problem), str(problem), "-o", str(tmp_path / "runs"), "--quiet"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "distinct names" in err[0], err
    assert not (tmp_path / "runs").exists()
