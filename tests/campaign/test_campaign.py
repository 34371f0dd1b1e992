"""Campaigns on real Dask (no mocks): a LocalCluster of 2 workers against a serial run, resume after Ctrl-C, a
worker killed during a case, an infeasible case, bad campaign files."""

from __future__ import annotations

import json
import math
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pyarrow.parquet as pq
import pytest
import yaml

from crabster_plan.campaign.run import TIMING_COLUMNS, run_campaign
from crabster_plan.campaign.spec import expand, load_campaign
from crabster_plan.cli import main

ROOT = Path(__file__).resolve().parents[2]
PROBLEMS = ROOT / "problems"


def write_base(folder: Path, intervals: int = 16, **task) -> Path:
    """The rear-leg swing on a coarse grid (fast cases), its robot by absolute path."""
    data = yaml.safe_load((PROBLEMS / "rear_leg_swing.yaml").read_text())
    data["robot"] = str(PROBLEMS / "robots" / "cr6000_rear_leg.yaml")
    data["transcription"]["intervals"] = intervals
    data["task"].update(task)
    path = folder / "base.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def write_campaign(folder: Path, parameters: dict, **extra) -> Path:
    base = write_base(folder)
    doc = {"kind": "campaign", "name": extra.pop("name", "test_campaign"), "base": base.name,
           "parameters": parameters, "case_outputs": {"plots": False, "retime": False}, **extra}
    path = folder / "campaign.yaml"
    path.write_text(yaml.safe_dump(doc, sort_keys=False))
    return path


SIX = {"duration": {"key": "task.duration_s", "values": [2.0, 2.5, 3.0]},
       "current": {"key": "fluid.current_m_s", "speed_m_s": [0.0, 0.2], "bearing_deg": [90]}}


def numbers(rows):
    return [{k: v for k, v in r.items() if k not in TIMING_COLUMNS} for r in rows]


def test_a_local_cluster_of_two_workers_gives_the_serial_table(tmp_path):
    camp = write_campaign(tmp_path, SIX)
    par = run_campaign(camp, tmp_path / "par", workers=2, progress=False)
    ser = run_campaign(camp, tmp_path / "ser", serial=True, progress=False)
    rows_p, rows_s = par.rows(), ser.rows()
    assert len(rows_p) == 6 and all(r["status"] == "verified" for r in rows_p), [r["message"] for r in rows_p]
    assert numbers(rows_p) == numbers(rows_s)  # bit for bit: the cases do not depend on where they run
    assert len({r["worker"] for r in rows_p}) == 2  # both workers took cases
    # the table on disk is the one in memory, and each figure is the case's own export
    table = pq.read_table(tmp_path / "par" / "results.parquet").to_pylist()
    assert numbers(table) == numbers(rows_p)
    for r in rows_p:
        meta = json.loads((tmp_path / "par" / "cases" / r["case"] / "solution.json").read_text())
        assert r["drag_energy_J"] == meta["verification"]["drag_energy_J"]
        assert r["iterations"] == meta["solver"]["iterations"]
        case_problem = yaml.safe_load((tmp_path / "par" / "inputs" / r["case"] / "problem.yaml").read_text())
        assert case_problem["task"]["duration_s"] == r["duration"]
    # physics: in still water a slower swing takes less energy from the water (drag ~ speed^2, energy ~ 1/T)
    still = sorted((r["duration"], r["drag_energy_J"]) for r in rows_p if r["current.speed_m_s"] == 0.0)
    assert still[0][1] > still[1][1] > still[2][1] > 0
    # a current along the sweep of the swing changes the energy: the cases really differ
    for d in (2.0, 2.5, 3.0):
        e = {r["current.speed_m_s"]: r["drag_energy_J"] for r in rows_p if r["duration"] == d}
        assert abs(e[0.2] - e[0.0]) > 0.05 * e[0.0]
    summary = (tmp_path / "par" / "summary.md").read_text()
    assert "6 parameter sets, 6 distinct cases" in summary and "verified 6" in summary
    # three columns (duration, speed, one bearing): a metric against each column
    assert (tmp_path / "par" / "metrics.png").stat().st_size > 10_000 and "`metrics.png`" in summary


def test_zero_speed_is_one_case_whatever_the_bearing_and_ids_follow_the_base(tmp_path):
    camp = write_campaign(tmp_path, {"current": {"key": "fluid.current_m_s", "speed_m_s": [0.0, 0.1],
                                                 "bearing_deg": [0, 90, 180]}})
    cases = expand(load_campaign(camp))
    ids = [c.id for c in cases]
    assert len(ids) == 6 and len(set(ids[:3])) == 1 and len(set(ids[3:])) == 3
    v = cases[4].problem["fluid"]["current_m_s"]  # 0.1 m/s from 90 degrees: along +y
    assert v[0] == 0.0 and math.isclose(v[1], 0.1) and v[2] == 0.0
    again = [c.id for c in expand(load_campaign(camp))]
    assert again == ids  # the same campaign is the same cases (resume finds them)
    base = tmp_path / "base.yaml"
    data = yaml.safe_load(base.read_text())
    data["task"]["duration_s"] = 2.5
    base.write_text(yaml.safe_dump(data))
    assert not set(c.id for c in expand(load_campaign(camp))) & set(ids)  # a changed base changes every id


def test_random_sampling_is_seeded(tmp_path):
    camp = write_campaign(tmp_path, {"duration": {"key": "task.duration_s", "values": {"range": [1.5, 3.0]}}},
                          sampling={"random": {"samples": 5, "seed": 3}})
    a = [c.values["duration"] for c in expand(load_campaign(camp))]
    b = [c.values["duration"] for c in expand(load_campaign(camp))]
    assert a == b and len(set(a)) == 5 and all(1.5 <= x <= 3.0 for x in a)


def test_a_robot_parameter_changes_the_robot_of_the_case(tmp_path):
    base = tmp_path / "stroke.yaml"
    data = yaml.safe_load((PROBLEMS / "stroke_rear_leg.yaml").read_text())
    data["robot"] = str(PROBLEMS / "robots" / "cr6000_rear_leg.yaml")
    base.write_text(yaml.safe_dump(data))
    doc = {"kind": "campaign", "name": "design", "base": "stroke.yaml", "parameters": {
        "width": {"key": "robot.legs.rear.joints.roll.link.segments.0.section.major_m", "values": [0.2, 0.4]},
        "gear": {"key": "robot.legs.rear.joints.hip_yaw.actuator.gear_ratio", "values": [150]}}}
    (tmp_path / "c.yaml").write_text(yaml.safe_dump(doc))
    cases = expand(load_campaign(tmp_path / "c.yaml"))
    legs = [c.robot["legs"][0]["joints"] for c in cases]
    assert [j[3]["link"]["segments"][0]["section"]["major_m"] for j in legs] == [0.2, 0.4]
    assert all(j[0]["actuator"]["gear_ratio"] == 150 for j in legs)
    assert yaml.safe_load((PROBLEMS / "robots" / "cr6000_rear_leg.yaml").read_text())["legs"][0]["joints"][0][
        "actuator"]["gear_ratio"] == 160  # the robot file itself is untouched


def _wait(cond, timeout: float, what: str) -> None:
    t0 = time.time()
    while not cond():
        if time.time() - t0 > timeout:
            raise AssertionError(f"timed out waiting for {what}")
        time.sleep(0.1)


def test_an_interrupted_campaign_resumes_with_only_the_missing_cases(tmp_path):
    camp = write_campaign(tmp_path, SIX)
    out = tmp_path / "out"
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    proc = subprocess.Popen([sys.executable, "-m", "crabster_plan", "campaign", str(camp), "-o", str(out),
                             "--workers", "1"], stderr=subprocess.PIPE, stdout=subprocess.PIPE, text=True, env=env)
    records = out / "records"
    _wait(lambda: records.is_dir() and len(list(records.glob("*.json"))) >= 2, 240, "two finished cases")
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    assert err.strip().splitlines()[-1] == "crabster-plan: interrupted"
    done = {p.name: p.read_bytes() for p in records.glob("*.json")}
    assert 2 <= len(done) < 6
    assert not (out / "results.parquet").exists()  # the table is written by a complete run only
    res = run_campaign(camp, out, serial=True, progress=False)
    assert sorted(res.computed) == sorted(c for c in {r["case"] for r in res.rows()} if f"{c}.json" not in done)
    assert {p.name: p.read_bytes() for p in records.glob("*.json") if p.name in done} == done  # kept as they were
    assert all(r["status"] == "verified" for r in res.rows())
    assert len(run_campaign(camp, out, serial=True, progress=False).computed) == 0  # nothing left to do


def test_a_worker_killed_during_a_case_has_the_case_run_again(tmp_path):
    camp = write_campaign(tmp_path, {"duration": {"key": "task.duration_s", "values": [2.0, 2.3, 2.6, 3.0]}})
    out = tmp_path / "out"
    box = {}
    th = threading.Thread(target=lambda: box.update(res=run_campaign(camp, out, workers=2, progress=False)))
    th.start()
    records = out / "records"
    _wait(lambda: records.is_dir() and any(records.glob("*.json")), 300, "the first finished case")
    # the worker that finished the first case took the next one at once (four cases, two workers): kill it
    first = json.loads(next(records.glob("*.json")).read_text())
    victim = int(first["worker"].rsplit(":", 1)[-1])
    t_kill = time.time()
    os.kill(victim, signal.SIGKILL)
    th.join(timeout=300)
    assert not th.is_alive()
    res = box["res"]
    assert all(r["status"] == "verified" for r in res.rows()), [r["message"] for r in res.rows()]
    later = [rec for rec in res.records.values() if rec["finished_at"] > t_kill]
    assert later and all(int(rec["worker"].rsplit(":", 1)[-1]) != victim for rec in later)


def test_an_infeasible_case_is_recorded_and_the_others_finish(tmp_path):
    camp = write_campaign(tmp_path, {"duration": {"key": "task.duration_s", "values": [0.15, 2.0]}})
    res = run_campaign(camp, tmp_path / "out", serial=True, progress=False)
    rows = {r["duration"]: r for r in res.rows()}
    assert rows[2.0]["status"] == "verified" and rows[2.0]["drag_energy_J"] > 0
    assert rows[0.15]["status"] == "failed" and "IPOPT returned" in rows[0.15]["message"]
    assert math.isnan(rows[0.15]["drag_energy_J"])
    assert "Cases that did not verify" in (tmp_path / "out" / "summary.md").read_text()


@pytest.mark.parametrize("params, extra, expect", [
    ({"x": {"key": "task.duration_s", "values": [-1.0]}}, {}, "case 0 (x=-1): task.duration_s"),
    ({"x": {"key": "robot.legs.front.joints.knee.limits.lower_deg", "values": [1]}}, {},
     "no element named 'front'"),
    ({"c": {"key": "fluid.current_m_s", "speed_m_s": [-0.1], "bearing_deg": [0]}}, {}, "expected a speed >= 0"),
    ({"a": {"key": "task.duration_s", "values": [1, 2]}, "b": {"key": "fluid.density_kg_m3", "values": [1000]}},
     {"sampling": "zip"}, "zip sampling needs lists of one length"),
    ({"x": {"key": "task.duration_s", "valuse": [1.0]}}, {}, "valuse"),
    ({"x": {"key": "task.duration_s", "values": [2.0]}}, {"summary": {"metrics": ["thrust"]}}, "summary.metrics[0]"),
    ({"status": {"key": "task.duration_s", "values": [2.0]}}, {}, "is a column of the results table"),
    ({"x": {"key": "task.duration_s", "values": [2.0]}}, {"warm_start": "y"}, "warm_start"),
])
def test_bad_campaign_files_get_one_line_and_exit_2(tmp_path, capsys, params, extra, expect):
    camp = write_campaign(tmp_path, params, **extra)
    assert main(["campaign", str(camp), "-o", str(tmp_path / "out"), "--quiet"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and expect in err[0] and str(camp) in err[0], err
    assert not (tmp_path / "out").exists()  # nothing ran, nothing was written


def test_a_folder_of_other_files_is_refused_before_any_work(tmp_path, capsys):
    camp = write_campaign(tmp_path, {"x": {"key": "task.duration_s", "values": [2.0]}})
    out = tmp_path / "mine"
    out.mkdir()
    (out / "notes.txt").write_text("mine\n")
    assert main(["campaign", str(camp), "-o", str(out), "--quiet"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "not a campaign folder" in err[0]
    assert sorted(p.name for p in out.iterdir()) == ["notes.txt"]


def test_warm_start_chaining_continues_from_the_neighbouring_case(tmp_path):
    params = {"duration": {"key": "task.duration_s", "values": [2.0, 2.5, 3.0]}}
    chained = run_campaign(write_campaign(tmp_path, params, warm_start="duration"), tmp_path / "warm",
                           serial=True, progress=False)
    cold_dir = tmp_path / "c"
    cold_dir.mkdir()
    cold = run_campaign(write_campaign(cold_dir, params), tmp_path / "cold", serial=True, progress=False)
    rows = chained.rows()
    recs = [chained.records[r["case"]] for r in rows]
    assert recs[0]["warm_start_from"] is None
    assert [r["warm_start_from"] for r in recs[1:]] == [rows[0]["case"], rows[1]["case"]]
    for r, c in zip(rows, cold.rows(), strict=True):
        assert r["status"] == c["status"] == "verified"
        # the same problem from another start: the same optimum
        assert math.isclose(r["objective"], c["objective"], rel_tol=1e-5)


def _small_stance(folder: Path) -> Path:
    data = yaml.safe_load((PROBLEMS / "postures" / "cr6000_stance.yaml").read_text())
    data["robot"] = str(PROBLEMS / "robots" / "cr6000.yaml")
    data["cases"] = [c for c in data["cases"] if c["name"] == "ahead_friction"]
    for k in ("sweep", "endurance", "grids"):
        data.pop(k, None)
    path = folder / "stance.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def test_a_stance_campaign_reports_friction_usage_that_scales_as_one_over_mu(tmp_path):
    _small_stance(tmp_path)
    doc = {"kind": "campaign", "name": "mu", "base": "stance.yaml",
           "parameters": {"mu": {"key": "friction", "values": [0.4, 0.6]}}}
    (tmp_path / "c.yaml").write_text(yaml.safe_dump(doc))
    rows = run_campaign(tmp_path / "c.yaml", tmp_path / "out", serial=True, progress=False).rows()
    assert all(r["status"] == "verified" for r in rows), [r["message"] for r in rows]
    u = {r["mu"]: r["best_friction_usage"] for r in rows}
    # usage = |f_t| / (mu f_n): the least-usage stance does not depend on mu, so usage * mu is one number
    assert 0 < u[0.6] < u[0.4]
    assert math.isclose(u[0.4] * 0.4, u[0.6] * 0.6, rel_tol=1e-4)


@pytest.mark.parametrize("args, expect", [(["--scheduler", "garbage"], "--scheduler"),
                                          (["--workers", "0"], "--workers"),
                                          (["--workers", "2", "--scheduler", "tcp://h:1"], "either")])
def test_bad_engine_options_get_one_line_and_exit_2(tmp_path, capsys, args, expect):
    camp = write_campaign(tmp_path, {"x": {"key": "task.duration_s", "values": [2.0]}})
    assert main(["campaign", str(camp), "-o", str(tmp_path / "out"), "--quiet", *args]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and expect in err[0], err
    assert not (tmp_path / "out").exists()


def test_a_campaign_runs_on_an_existing_cluster_given_by_its_scheduler_address(tmp_path):
    from distributed import LocalCluster

    camp = write_campaign(tmp_path, {"duration": {"key": "task.duration_s", "values": [2.0, 3.0]}})
    with LocalCluster(n_workers=1, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        res = run_campaign(camp, tmp_path / "out", scheduler=cluster.scheduler_address, progress=False)
        assert len(cluster.scheduler.workers) == 1  # the cluster outlives the campaign: it is not ours to close
    ser = run_campaign(camp, tmp_path / "ser", serial=True, progress=False)
    assert numbers(res.rows()) == numbers(ser.rows())
    assert all(r["status"] == "verified" for r in res.rows())
