"""The one job executor of the studies and comparisons: independent jobs in this process or in a pool of processes.

Every study's ``--workers`` goes through :func:`run_jobs`. It is a plain map: ``fn(*args)`` for each job, the
values back in the jobs' order, ``done`` called as each one finishes (for progress). A later executor (Dask's
``client.map`` / ``as_completed``) can replace the body without touching a study.
"""

from __future__ import annotations

import signal
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from multiprocessing import get_context


def run_jobs(fn: Callable, jobs: Sequence[tuple], workers: int = 1,
             done: Callable[[int, int, object], None] | None = None) -> list:
    """``[fn(*job) for job in jobs]``, in ``workers`` processes when ``workers > 1`` and there is more than one job.

    Processes are started with ``spawn`` (each loads the compiled functions from the disk cache), so ``fn`` must
    be a module-level function and the jobs picklable. ``done(k, i, value)`` is called in this process after
    each job finishes: ``k`` counts the finished jobs (1, 2, ...), ``i`` is the job's index in ``jobs``. The
    values do not depend on ``workers``.
    """
    values: list = [None] * len(jobs)
    if workers <= 1 or len(jobs) <= 1:
        for i, job in enumerate(jobs):
            values[i] = fn(*job)
            if done is not None:
                done(i + 1, i, values[i])
        return values
    with worker_pool(min(workers, len(jobs))) as pool:
        futures = {pool.submit(fn, *job): i for i, job in enumerate(jobs)}
        for k, fut in enumerate(as_completed(futures), start=1):
            i = futures[fut]
            values[i] = fut.result()
            if done is not None:
                done(k, i, values[i])
    return values


def _ignore_sigint() -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)


class worker_pool:  # noqa: N801 (used like a function: ``with worker_pool(n) as pool``)
    """A ``spawn`` process pool for the long studies whose workers leave Ctrl-C to the main process: on Ctrl-C
    (or any error) in the main process the pending jobs are cancelled and the workers stopped at once, so the
    command ends with the single "interrupted" line instead of waiting for them or printing their tracebacks."""

    def __init__(self, max_workers: int) -> None:
        self.pool = ProcessPoolExecutor(max_workers=max_workers, mp_context=get_context("spawn"),
                                        initializer=_ignore_sigint)

    def __enter__(self):
        return self.pool

    def __exit__(self, exc_type, exc, tb) -> bool:
        if exc_type is None:
            self.pool.shutdown(wait=True)
            return False
        procs = list((getattr(self.pool, "_processes", None) or {}).values())
        self.pool.shutdown(wait=False, cancel_futures=True)
        for p in procs:
            p.terminate()
        for p in procs:
            p.join(5)
            if p.is_alive():  # still starting up on a loaded machine, or stuck in C code: SIGKILL
                p.kill()
                p.join()  # a killed process always ends; on a loaded machine the kernel may take over 5 s
        return False
