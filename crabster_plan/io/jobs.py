"""The one job executor of the studies, comparisons and campaigns: Dask ``distributed``.

Every study's ``--workers`` goes through :func:`run_jobs`, a plain map: ``fn(*args)`` for each job, the values back
in the jobs' order, ``done`` called as each one finishes (for progress). With more than one worker the jobs run on
a Dask ``LocalCluster`` of that many single-threaded worker processes (:func:`dask_client`), the same engine a
campaign runs on (``crabster-plan campaign``), which can also be an existing cluster (``--scheduler``). We use
Dask rather than a process pool of our own because it already does what a pool of long numerical jobs needs and
ours did not: worker processes that die are replaced and their jobs rescheduled, the same code runs on one
machine or many, and its scheduler reports which jobs are running.
"""

from __future__ import annotations

import contextlib
import logging
import multiprocessing
import os
import signal
from collections.abc import Callable, Iterator, Sequence

from crabster_plan.io.errors import InputError

WORKER_ENV = {"CRABSTER_PLAN_THREADS": "1", "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1"}
STUDY_ENV: dict = {}
# a job whose worker process died is run again on another worker this many times, then reported as lost
ALLOWED_FAILURES = 2


def _quiet_worker() -> None:
    # Ctrl-C is the main process's to handle (it stops the cluster); a worker that took it too would print a
    # traceback per running job
    signal.signal(signal.SIGINT, signal.SIG_IGN)


@contextlib.contextmanager
def dask_client(workers: int | None = None, scheduler: str | None = None,
                worker_env: dict | None = WORKER_ENV, start_method: str = "spawn") -> Iterator:
    """A ``distributed.Client``: on the cluster at ``scheduler`` (``tcp://HOST:PORT``), or on a ``LocalCluster``
    of ``workers`` single-threaded processes (default: one per core) that is closed on the way out (also on
    Ctrl-C or an error, so no worker outlives the command). ``start_method`` starts the local workers
    (``multiprocessing``'s: ``spawn``, or ``fork`` where the system has it, see :func:`run_jobs`)."""
    import dask
    from distributed import Client, LocalCluster

    # Dask's own monitors take the GIL from the job's thread: the statistical profiler samples every thread's
    # stack each 10 ms (without it a 10-case campaign of rear-leg swings ran its cases in a median 0.726 s instead
    # of 0.772 s, the slowest in 0.76 s instead of 1.42 s), the memory and system monitors poll psutil every
    # 100-500 ms (the stance study took 41.7-44.8 s with them, 35.8-37.1 s at 5 s intervals, 37.3-38.5 s on the
    # process pool it replaces). Nothing of ours reads them, and the jobs return small results: no spilling
    dask.config.set({"distributed.scheduler.allowed-failures": ALLOWED_FAILURES,
                     "distributed.worker.daemon": False,
                     "distributed.worker.profile.enabled": False,
                     "distributed.worker.memory.target": False, "distributed.worker.memory.spill": False,
                     "distributed.worker.memory.pause": False, "distributed.worker.memory.terminate": False,
                     "distributed.worker.memory.monitor-interval": "5s",
                     "distributed.admin.system-monitor.interval": "5s",
                     "distributed.admin.system-monitor.gil.enabled": False,
                     # a job goes to a worker when it is free, not queued behind a running one: the callers submit
                     # the longest first, and at the default 1.1 a second long job could wait on a busy worker
                     # while the other worker runs out of work
                     "distributed.scheduler.worker-saturation": 1.0,
                     "distributed.worker.multiprocessing-method": start_method})
    if scheduler is not None:
        try:
            client = Client(scheduler, timeout="5s")
        except (OSError, TimeoutError, ValueError) as exc:
            raise InputError(None, "--scheduler", f"cannot reach a Dask scheduler at {scheduler!r} ({exc})") from None
        try:
            yield client
        finally:
            client.close()
        return
    n = workers or os.cpu_count() or 1
    # one thread per worker process (the derivative maps, MUMPS' OpenMP, BLAS): the cluster is the parallelism,
    # and threads inside each of N busy workers would only contend for the same N cores
    cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=None,
                           silence_logs=logging.CRITICAL, env=dict(worker_env or {}))
    client = Client(cluster)
    try:
        client.run(_quiet_worker)
        yield client
    finally:
        with contextlib.suppress(Exception):
            client.close(timeout=10)
        with contextlib.suppress(Exception):
            cluster.close(timeout=10)


def run_jobs(fn: Callable, jobs: Sequence[tuple], workers: int = 1,
             done: Callable[[int, int, object], None] | None = None, fork: bool = False) -> list:
    """``[fn(*job) for job in jobs]``, on a Dask ``LocalCluster`` of ``workers`` processes when ``workers > 1``
    and there is more than one job.

    ``fork``: the workers are forked from this process (where the system can), so they start with its imports
    (numpy, CasADi, the package: about 0.6 s a worker, and the cluster was up in 0.8 s instead of 3 s on this
    machine under load) instead of importing them again. Only for a caller that has started no threads of its
    own (a forked child has only the thread that forked it: a thread pool the caller made would never run the
    child's tasks).

    ``fn`` must be a module-level function and the jobs picklable (each worker loads the compiled functions from
    the disk cache). ``done(k, i, value)`` is called in this process after each job finishes: ``k`` counts the
    finished jobs (1, 2, ...), ``i`` is the job's index in ``jobs``. The values do not depend on ``workers``. An
    exception of a job is raised here (the others are cancelled).
    """
    values: list = [None] * len(jobs)
    if workers <= 1 or len(jobs) <= 1:
        for i, job in enumerate(jobs):
            values[i] = fn(*job)
            if done is not None:
                done(i + 1, i, values[i])
        return values
    from distributed import as_completed

    method = "fork" if fork and "fork" in multiprocessing.get_all_start_methods() else "spawn"
    with dask_client(min(workers, len(jobs)), worker_env=STUDY_ENV, start_method=method) as client:
        futures = [client.submit(fn, *job, pure=False, key=f"job-{i}-{os.getpid()}") for i, job in enumerate(jobs)]
        index = {f.key: i for i, f in enumerate(futures)}
        try:
            for k, fut in enumerate(as_completed(futures), start=1):
                i = index[fut.key]
                values[i] = fut.result()
                if done is not None:
                    done(k, i, values[i])
        finally:
            client.cancel(futures)
    return values
