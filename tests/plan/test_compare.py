"""``compare``'s plans as independent jobs: a worker process gives the numbers this process gives, bit for bit,
and the baseline is the closed-form quintic evaluated with the exact model."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from crabster_plan.io.jobs import run_jobs
from crabster_plan.plan.problem import load_problem
from crabster_plan.plan.run import compare_job

ROOT = Path(__file__).resolve().parents[2]


def test_compare_rows_do_not_depend_on_the_process():
    problem = load_problem(ROOT / "problems" / "rear_leg_swing.yaml", intervals=12)
    jobs = [(problem, "drag"), (problem, "baseline")]
    here = run_jobs(compare_job, jobs, workers=1)
    there = run_jobs(compare_job, jobs, workers=2)
    for a, b in zip(here, there, strict=True):
        assert a["plan"] == b["plan"]
        for key in ("drag_energy_J", "electrical_energy_J", "peak_torque_ratio"):
            assert float(a[key]).hex() == float(b[key]).hex(), (a["plan"], key)
        assert np.array_equal(a["peak_torque"], b["peak_torque"])
        assert a["verified"] == b["verified"]
    drag, base = here
    assert drag["verified"] and base["verified"]
    # the drag-optimal plan takes less energy from the water than the quintic between the same postures
    assert drag["drag_energy_J"] < 0.8 * base["drag_energy_J"]
    assert base["solve_s"] is None and drag["iterations"] > 0
