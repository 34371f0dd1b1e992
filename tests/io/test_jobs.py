"""The job executor (crabster_plan.io.jobs.run_jobs): the values in the jobs' order whatever runs them, and forked
workers starting with what this process has set up."""

from __future__ import annotations

from crabster_plan.io.jobs import run_jobs

STATE = {"set up": False}


def _job(k: int, n: int) -> tuple[int, int, bool]:
    return k, sum(i * i for i in range(n)), STATE["set up"]


def test_forked_workers_give_the_serial_values_in_order_and_inherit_the_parent_state():
    jobs = [(k, 2000 * (5 - k)) for k in range(5)]  # the longest first, as the studies submit them
    STATE["set up"] = True  # only this process has it: a spawned worker would import the module afresh
    try:
        here = run_jobs(_job, jobs, workers=1)
        seen = []
        forked = run_jobs(_job, jobs, workers=2, done=lambda k, i, v: seen.append((k, i)), fork=True)
    finally:
        STATE["set up"] = False
    assert forked == here == [(k, sum(i * i for i in range(n)), True) for k, n in jobs]
    assert sorted(k for k, _ in seen) == [1, 2, 3, 4, 5] and sorted(i for _, i in seen) == list(range(5))
