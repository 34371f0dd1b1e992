"""One run, one output folder: a command's folder holds exactly one run's files, replaced in one step.

- a verified run then an unverified run into the same folder leaves only the second run's files;
- Ctrl-C (a KeyboardInterrupt injected) during verification, export or plotting: exit 130, the single message
  ``crabster-plan: interrupted``, the previous folder byte-identical, no temporary folder left;
- Ctrl-C inside CasADi (a RuntimeError ending in "KeyboardInterrupt") and IPOPT's ``User_Requested_Stop``
  are interrupts too, not a "fails verification" export or a solver failure;
- a solver failure leaves the previous folder byte-identical;
- a folder that holds files the command does not write is refused before any work (exit 2);
- ``plot`` finds the problem from another working directory, refuses an edited problem (exit 2) unless
  ``--problem``, and redraws atomically.

Cheap problems: the rear-leg swing with 10 intervals (its compiled NLP comes from the disk cache).
"""

from __future__ import annotations

import hashlib
import json
import os
import sys
from pathlib import Path

import pytest
import yaml

from crabster_plan.cli import main

ROOT = Path(__file__).resolve().parents[1]
PROBLEMS = ROOT / "problems"


def swing(tmp_path: Path, name: str = "swing.yaml", **changes) -> Path:
    data = yaml.safe_load((PROBLEMS / "rear_leg_swing.yaml").read_text(encoding="utf-8"))
    data["robot"] = str(PROBLEMS / "robots" / "cr6000_rear_leg.yaml")
    data["transcription"]["intervals"] = 10
    for key, value in changes.items():
        data[key] = value
    path = tmp_path / name
    path.write_text(yaml.safe_dump(data, sort_keys=False), encoding="utf-8")
    return path


def snapshot(folder: Path) -> dict[str, str]:
    """Relative path -> SHA-256 of every file under ``folder``."""
    return {str(p.relative_to(folder)): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(folder.rglob("*")) if p.is_file()}


def leftovers(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.parent.iterdir() if p.name.startswith(f".{folder.name}."))


def solve(capsys, problem: Path, out: Path, *extra: str) -> tuple[int, str, str]:
    capsys.readouterr()
    rc = main(["solve", str(problem), "-o", str(out), "--quiet", *extra])
    cap = capsys.readouterr()
    return rc, cap.out, cap.err


@pytest.fixture(scope="module")
def verified(tmp_path_factory) -> tuple[Path, Path, dict[str, str]]:
    """A verified solve (plots, retimed) of the cheap swing: (problem file, output folder, its snapshot)."""
    tmp = tmp_path_factory.mktemp("discipline")
    problem = swing(tmp)
    out = tmp / "runs" / "swing"
    assert main(["solve", str(problem), "-o", str(out), "--quiet"]) == 0
    return problem, out, snapshot(out)


def fresh_copy(verified, tmp_path: Path) -> tuple[Path, Path, dict[str, str]]:
    """The verified folder copied into ``tmp_path`` (tests that write into it do not disturb the others)."""
    import shutil

    problem, out, snap = verified
    dst = tmp_path / "out"
    shutil.copytree(out, dst)
    assert snapshot(dst) == snap
    return problem, dst, snap


# ---- a verified run, then an unverified run into the same folder -------------------------------------------
def test_unverified_run_replaces_the_whole_folder(verified, tmp_path, capsys, monkeypatch):
    import crabster_plan.plan.run as pipeline
    from crabster_plan.plan.verify import verify as real_verify

    problem, out, _ = fresh_copy(verified, tmp_path)
    assert {"trajectory.csv", "retimed.csv", "solution.json", "joints.png"} <= set(snapshot(out))

    def failing(*args, **kwargs):
        import dataclasses

        ver = real_verify(*args, **kwargs)
        return dataclasses.replace(ver, passed=False, reasons=("torque of knee reaches 1.5 x its limit",))

    monkeypatch.setattr(pipeline, "verify", failing)
    rc, _, err = solve(capsys, problem, out, "--no-plots", "--no-retime")
    assert rc == 3, err
    assert "fails verification" in err
    names = sorted(p.name for p in out.iterdir())
    assert names == ["solution.json", "trajectory_UNVERIFIED.csv", "trajectory_UNVERIFIED.npz"], names
    assert json.loads((out / "solution.json").read_text(encoding="utf-8"))["verified"] is False
    assert not (out / "trajectory.csv").exists()
    assert leftovers(out) == []


# ---- Ctrl-C at any point ---------------------------------------------------------------------------------
def _interrupt(*args, **kwargs):
    raise KeyboardInterrupt


def _casadi_interrupt(*args, **kwargs):
    raise RuntimeError("Error in Function::call for 'acc' [MXFunction] at .../function.cpp:514:\nKeyboardInterrupt")


@pytest.mark.parametrize("where", ["verification", "resimulation", "export", "plotting", "retiming"])
def test_ctrl_c_leaves_the_previous_folder_byte_identical(verified, tmp_path, capsys, monkeypatch, where):
    import crabster_plan.io.figures as figures
    import crabster_plan.motion.simulate as simulate
    import crabster_plan.plan.run as pipeline

    problem, out, snap = fresh_copy(verified, tmp_path)
    if where == "verification":
        monkeypatch.setattr(pipeline, "verify", _interrupt)
    elif where == "resimulation":
        # CasADi turns Ctrl-C inside its C++ code into a RuntimeError; it used to become "fails verification"
        monkeypatch.setattr(simulate, "step_function", lambda *a, **k: _CasadiStep())
    elif where == "export":
        export_mod = sys.modules["crabster_plan.plan.export"]  # (the package's ``export`` is the function)
        monkeypatch.setattr(export_mod, "csv_text", _interrupt)
    elif where == "plotting":
        monkeypatch.setattr(figures, "plot_stick_strip", _interrupt)
    else:
        monkeypatch.setattr(pipeline, "retime_path", _interrupt)
    capsys.readouterr()
    rc = main(["solve", str(problem), "-o", str(out), "--quiet"])
    err = capsys.readouterr().err
    assert rc == 130
    assert err.strip().splitlines() == ["crabster-plan: interrupted"], err
    assert snapshot(out) == snap
    assert leftovers(out) == []


class _CasadiStep:
    """Stands in for the simulation step: its batched calls raise CasADi's form of a Ctrl-C."""

    def mapaccum(self, *args):
        return self

    def map(self, *args):
        return self

    def __call__(self, *args, **kwargs):
        _casadi_interrupt()


def test_ipopt_user_requested_stop_is_an_interrupt(verified, tmp_path, capsys, monkeypatch):
    """Ctrl-C while IPOPT is in the progress callback: IPOPT returns User_Requested_Stop; exit 130, not 3."""
    import crabster_plan.ocp.nlp as planner

    problem, out, snap = fresh_copy(verified, tmp_path)

    class Stopped:
        def __init__(self, *args, **kwargs):
            pass

        def __call__(self, **kwargs):
            import numpy as np

            return {"x": np.zeros(1)}

        def stats(self):
            return {"return_status": "User_Requested_Stop", "success": False}

    monkeypatch.setattr(planner.ca, "nlpsol", Stopped)
    capsys.readouterr()
    assert main(["solve", str(problem), "-o", str(out)]) == 130
    assert capsys.readouterr().err.strip().splitlines()[-1] == "crabster-plan: interrupted"
    assert snapshot(out) == snap


# ---- a solver failure ---------------------------------------------------------------------------------------
def test_solver_failure_leaves_the_previous_folder_byte_identical(verified, tmp_path, capsys):
    problem, out, snap = fresh_copy(verified, tmp_path)
    data = yaml.safe_load(problem.read_text(encoding="utf-8"))
    data["task"]["duration_s"] = 0.1  # far beyond the torque limits
    data["solver"]["ipopt"] = {"max_iter": 50}
    bad = tmp_path / "too_fast.yaml"
    bad.write_text(yaml.safe_dump(data, sort_keys=False), encoding="utf-8")
    rc, _, err = solve(capsys, bad, out)
    assert rc == 3 and "IPOPT returned" in err
    assert snapshot(out) == snap
    assert leftovers(out) == []


# ---- the output place is checked before any work -------------------------------------------------------------
def test_a_folder_of_other_files_is_refused_before_any_work(tmp_path, capsys):
    problem = swing(tmp_path)
    # the problem file itself sits in the folder: replacing the folder would delete it
    rc, _, err = solve(capsys, problem, tmp_path)
    assert rc == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "swing.yaml" in lines[0] and "refusing to replace" in lines[0], err
    assert problem.exists()


def test_retime_into_a_solve_folder_is_refused(verified, tmp_path, capsys):
    problem, out, snap = fresh_copy(verified, tmp_path)
    capsys.readouterr()
    rc = main(["retime", str(out), "--robot", str(PROBLEMS / "robots" / "cr6000_rear_leg.yaml"), "-o", str(out)])
    err = capsys.readouterr().err
    assert rc == 2 and "refusing to replace" in err and len(err.strip().splitlines()) == 1, err
    assert snapshot(out) == snap


def test_retime_twice_leaves_one_run(verified, tmp_path, capsys, monkeypatch):
    _, out, _ = verified
    dst = tmp_path / "retimed"
    robot = str(PROBLEMS / "robots" / "cr6000_rear_leg.yaml")
    assert main(["retime", str(out), "--robot", robot, "-o", str(dst)]) == 0
    first = snapshot(dst)
    assert "retimed.csv" in first
    import crabster_plan.plan.run as pipeline

    monkeypatch.setattr(pipeline, "retime", _interrupt, raising=False)
    import crabster_plan.motion.retime as retime_mod

    monkeypatch.setattr(retime_mod, "retime", _interrupt)
    capsys.readouterr()
    assert main(["retime", str(out), "--robot", robot, "-o", str(dst)]) == 130
    assert capsys.readouterr().err.strip() == "crabster-plan: interrupted"
    assert snapshot(dst) == first
    assert leftovers(dst) == []


# ---- plot ------------------------------------------------------------------------------------------------
def test_plot_from_another_working_directory(verified, tmp_path, capsys, monkeypatch):
    problem, out, snap = fresh_copy(verified, tmp_path)
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    monkeypatch.chdir(elsewhere)
    capsys.readouterr()
    assert main(["plot", str(out)]) == 0, capsys.readouterr().err
    assert "joints.png" in capsys.readouterr().out
    after = snapshot(out)
    assert set(after) == set(snap)
    for name in snap:  # only the redrawn figures may change
        if not name.endswith(".png"):
            assert after[name] == snap[name], name


def test_plot_redraws_every_figure_of_the_solve_the_same_twice(verified, tmp_path, capsys):
    """``plot`` rewrites every PNG the solve wrote (the plan's four and the retimed path's two), nothing else;
    drawn twice the figures are byte-identical (Agg is deterministic), and the retimed path's figures equal the
    solve's own (the path retimed again as the solve did)."""
    _, out, snap = fresh_copy(verified, tmp_path)
    pngs = sorted(n for n in snap if n.endswith(".png"))
    assert pngs == sorted(f"{n}.png" for n in ("joints", "water_power", "torque_breakdown", "postures",
                                               "phase_plane", "retimed_limits"))
    inodes = {n: (out / n).stat().st_ino for n in pngs}
    capsys.readouterr()
    assert main(["plot", str(out)]) == 0
    wrote = sorted(line.split("/")[-1] for line in capsys.readouterr().out.splitlines() if line.startswith("wrote"))
    assert wrote == pngs
    first = snapshot(out)
    assert set(first) == set(snap)
    assert all((out / n).stat().st_ino != inodes[n] for n in pngs)  # each file written anew
    assert all(first[n] == snap[n] for n in snap if not n.endswith(".png"))
    assert first["retimed_limits.png"] == snap["retimed_limits.png"]
    assert first["phase_plane.png"] == snap["phase_plane.png"]
    assert main(["plot", str(out)]) == 0
    assert snapshot(out) == first


def test_plot_of_a_shipped_style_folder_from_elsewhere(verified, tmp_path, capsys, monkeypatch):
    """As the shipped results: ``problem_file`` relative to the repository root (an ancestor of the folder),
    no path relative to the folder; plotted from another working directory."""
    import shutil

    problem, out, snap = fresh_copy(verified, tmp_path)
    shutil.copy2(problem, tmp_path / "swing.yaml")
    meta = json.loads((out / "solution.json").read_text(encoding="utf-8"))
    meta.pop("problem_file_from_output", None)
    meta["problem_file"] = "swing.yaml"
    (out / "solution.json").write_text(json.dumps(meta), encoding="utf-8")
    (tmp_path / "elsewhere").mkdir()
    monkeypatch.chdir(tmp_path / "elsewhere")
    capsys.readouterr()
    assert main(["plot", str(out)]) == 0, capsys.readouterr().err


def test_plot_refuses_an_edited_problem_unless_told(verified, tmp_path, capsys):
    problem, out, snap = fresh_copy(verified, tmp_path)
    edited = tmp_path / "edited.yaml"
    edited.write_text(problem.read_text(encoding="utf-8"), encoding="utf-8")
    meta = json.loads((out / "solution.json").read_text(encoding="utf-8"))
    meta["problem_file"] = str(edited)
    meta.pop("problem_file_from_output", None)
    (out / "solution.json").write_text(json.dumps(meta), encoding="utf-8")
    snap = snapshot(out)
    edited.write_text(edited.read_text(encoding="utf-8").replace("duration_s: 2.0", "duration_s: 2.5"),
                      encoding="utf-8")
    capsys.readouterr()
    assert main(["plot", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "edited.yaml" in err[0] and "SHA-256" in err[0] and "--problem" in err[0], err
    assert snapshot(out) == snap
    assert main(["plot", str(out), "--problem", str(edited)]) == 0


def test_ctrl_c_while_plotting_leaves_the_folder_byte_identical(verified, tmp_path, capsys, monkeypatch):
    import crabster_plan.io.figures as figures

    _, out, snap = fresh_copy(verified, tmp_path)
    monkeypatch.setattr(figures, "plot_stick_strip", _interrupt)
    capsys.readouterr()
    assert main(["plot", str(out)]) == 130
    err = capsys.readouterr().err.strip().splitlines()
    assert err[-1] == "crabster-plan: interrupted" and err[:-1] == ["rear_leg_swing: evaluating the exact model on "
                                                                   "the fine grid", "rear_leg_swing: plotting"], err
    assert snapshot(out) == snap
    assert leftovers(out) == []


# ---- progress ---------------------------------------------------------------------------------------------
def test_solve_says_what_it_is_doing_when_piped(verified, tmp_path, capsys):
    problem, _, _ = verified
    capsys.readouterr()
    assert main(["solve", str(problem), "-o", str(tmp_path / "o"), "--no-plots"]) == 0
    err = capsys.readouterr().err
    for phase in ("building the NLP", "solving", "verifying", "exporting", "retiming"):
        assert f"rear_leg_swing: {phase}" in err, err


# ---- compare and stroke: the same discipline ------------------------------------------------------------------
def fake_folder(folder: Path, files: dict[str, str]) -> dict[str, str]:
    for name, text in files.items():
        (folder / name).parent.mkdir(parents=True, exist_ok=True)
        (folder / name).write_text(text, encoding="utf-8")
    return snapshot(folder)


def test_compare_interrupted_while_plotting_leaves_the_previous_folder(tmp_path, capsys, monkeypatch):
    import crabster_plan.plan.plots as plots

    problem = swing(tmp_path)
    out = tmp_path / "plans"
    snap = fake_folder(out, {"comparison.md": "# previous\n", "comparison.csv": "problem\n", "comparison.png": "png"})
    monkeypatch.setattr(plots, "plot_comparison", _interrupt)
    capsys.readouterr()
    assert main(["compare", str(problem), "-o", str(out), "--quiet"]) == 130
    assert capsys.readouterr().err.strip() == "crabster-plan: interrupted"
    assert snapshot(out) == snap
    assert leftovers(out) == []


def test_stroke_interrupted_while_exporting_leaves_the_previous_folder(tmp_path, capsys, monkeypatch, virtual_machine):
    import crabster_plan.stroke.run as stroke

    out = tmp_path / "strokes"
    snap = fake_folder(out, {"summary.md": "# previous\n", "summary.csv": "problem\n",
                             "rear_leg_stroke/stroke.json": "{}\n", "rear_leg_stroke/stroke.csv": "t\n"})
    monkeypatch.setattr(stroke, "export_stroke", _interrupt)
    capsys.readouterr()
    assert main(["stroke", str(PROBLEMS / "stroke_rear_leg.yaml"), "-o", str(out), "--intervals", "10",
                 "--no-retime", "--no-plots", "--quiet"]) == 130
    assert capsys.readouterr().err.strip() == "crabster-plan: interrupted"
    assert snapshot(out) == snap
    assert leftovers(out) == [] and leftovers(out / "rear_leg_stroke") == []


def test_bench_files_are_written_as_one_unit(tmp_path, monkeypatch):
    """``bench stroke`` writes bench_stroke.md and its section of bench_solve.md together, or neither."""
    import crabster_plan.io.atomic as atomic

    a, b = tmp_path / "bench_stroke.md", tmp_path / "bench_solve.md"
    a.write_text("old a\n", encoding="utf-8")
    b.write_text("old b\n", encoding="utf-8")
    real = Path.write_text
    calls = []

    def flaky(self, *args, **kwargs):
        calls.append(self)
        if len(calls) == 2:
            raise KeyboardInterrupt
        return real(self, *args, **kwargs)

    monkeypatch.setattr(atomic.Path, "write_text", flaky)
    with pytest.raises(KeyboardInterrupt):
        atomic.write_files_atomic({a: "new a\n", b: "new b\n"})
    monkeypatch.setattr(atomic.Path, "write_text", real)
    assert a.read_text(encoding="utf-8") == "old a\n" and b.read_text(encoding="utf-8") == "old b\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bench_solve.md", "bench_stroke.md"]
    atomic.write_files_atomic({a: "new a\n", b: "new b\n"})
    assert a.read_text(encoding="utf-8") == "new a\n" and b.read_text(encoding="utf-8") == "new b\n"


def test_the_job_cluster_stops_its_workers_on_ctrl_c():
    """The studies' and campaigns' Dask cluster: Ctrl-C in the main process stops the workers at once (no
    waiting for their jobs), and no worker process outlives the block."""
    import time

    import psutil

    from crabster_plan.io.jobs import dask_client

    t0 = time.perf_counter()
    with pytest.raises(KeyboardInterrupt), dask_client(1) as client:
        client.submit(time.sleep, 60, pure=False)
        pids = list(client.run(os.getpid).values())
        time.sleep(0.5)
        raise KeyboardInterrupt
    assert time.perf_counter() - t0 < 30
    time.sleep(1.0)
    assert pids and not any(psutil.pid_exists(p) and psutil.Process(p).status() != psutil.STATUS_ZOMBIE
                            for p in pids)


def test_postures_interrupted_while_writing_leaves_the_previous_folder(tmp_path, capsys, monkeypatch):
    import crabster_plan.posture.scara as postures

    out = tmp_path / "scara"
    snap = fake_folder(out, {"summary.md": "# previous\n", "fig7.csv": "angle_deg\n", "fig7.png": "png"})
    monkeypatch.setattr(postures, "summary_markdown", _interrupt)
    capsys.readouterr()
    assert main(["postures", str(PROBLEMS / "scara_paper.yaml"), "-o", str(out)]) == 130
    assert capsys.readouterr().err.strip().splitlines()[-1] == "crabster-plan: interrupted"
    assert snapshot(out) == snap
    assert leftovers(out) == []


def test_postures_refuses_a_folder_of_other_files(tmp_path, capsys):
    out = tmp_path / "mine"
    fake_folder(out, {"notes.txt": "mine\n"})
    capsys.readouterr()
    assert main(["postures", str(PROBLEMS / "scara_paper.yaml"), "-o", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "notes.txt" in err[0], err
    assert (out / "notes.txt").read_text(encoding="utf-8") == "mine\n"


def test_a_commit_killed_between_its_renames_is_recovered(tmp_path):
    """SIGKILL between moving the previous folder aside and moving the new one in: the next run puts the
    previous folder back before anything else."""
    from crabster_plan.io.atomic import OutputFolder

    out = tmp_path / "out"
    old = tmp_path / ".out.old-999999999"  # a process that does not exist
    fake_folder(old, {"solution.json": "{}\n", "trajectory.csv": "t\n"})
    stale = tmp_path / ".out.tmp-999999999"
    fake_folder(stale, {"trajectory.csv": "half\n"})
    folder = OutputFolder(out, files=("solution.json", "trajectory.csv"), markers=("solution.json",))
    assert sorted(p.name for p in out.iterdir()) == ["solution.json", "trajectory.csv"]
    with folder as tmp:
        (tmp / "solution.json").write_text("{\"new\": true}\n", encoding="utf-8")
    assert sorted(p.name for p in out.iterdir()) == ["solution.json"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]


def test_ctrl_c_swallowed_by_ipopt_is_an_interrupt(verified, tmp_path, capsys, monkeypatch):
    """Ctrl-C that lands in a function evaluation inside IPOPT comes back as NonIpopt_Exception_Thrown (seen with a
    real SIGINT on `stroke`): still exit 130, not a solver failure."""
    import contextlib
    import signal

    import crabster_plan.ocp.nlp as planner

    problem, out, snap = fresh_copy(verified, tmp_path)

    class Swallowing:
        def __init__(self, *args, **kwargs):
            pass

        def __call__(self, **kwargs):
            import numpy as np

            with contextlib.suppress(KeyboardInterrupt):  # what CasADi does with a Ctrl-C in its callbacks
                signal.raise_signal(signal.SIGINT)
            return {"x": np.zeros(1)}

        def stats(self):
            return {"return_status": "NonIpopt_Exception_Thrown", "success": False}

    monkeypatch.setattr(planner.ca, "nlpsol", Swallowing)
    capsys.readouterr()
    assert main(["solve", str(problem), "-o", str(out), "--quiet"]) == 130
    assert capsys.readouterr().err.strip() == "crabster-plan: interrupted"
    assert snapshot(out) == snap


def test_a_ctrl_c_swallowed_anywhere_still_ends_the_command(verified, tmp_path, capsys, monkeypatch):
    """A real SIGINT whose KeyboardInterrupt something swallows (as some CasADi paths do) is noted: the command
    ends with exit 130 at the next phase, before any commit."""
    import contextlib
    import signal

    import crabster_plan.plan.run as pipeline

    problem, out, snap = fresh_copy(verified, tmp_path)
    real = pipeline.Transcription

    def swallowing(*args, **kwargs):
        with contextlib.suppress(KeyboardInterrupt):
            signal.raise_signal(signal.SIGINT)
        return real(*args, **kwargs)

    monkeypatch.setattr(pipeline, "Transcription", swallowing)
    capsys.readouterr()
    assert main(["solve", str(problem), "-o", str(out), "--quiet"]) == 130
    assert capsys.readouterr().err.strip() == "crabster-plan: interrupted"
    assert snapshot(out) == snap
    assert leftovers(out) == []
