"""One case of a campaign, as a Dask task: run the problem kind into the case's folder, read its key figures back,
write the case's record. Never raises for a case that fails (infeasible, unverified, an exception): that is
recorded; only Ctrl-C goes through."""

from __future__ import annotations

import contextlib
import io
import json
import os
import socket
import time
from dataclasses import dataclass
from pathlib import Path

from crabster_plan.campaign.kinds import KINDS
from crabster_plan.io.atomic import write_text_atomic
from crabster_plan.io.errors import CrabsterError, VerificationError

# what a record's status means; only "verified" cases are not run again by a later run of the campaign
STATUSES = ("verified", "unverified", "failed", "error", "lost")


@dataclass(frozen=True)
class CaseTask:
    """What a worker needs to run one case: the case ``id``, the problem ``kind``, the resolved ``problem``
    file, the case's output folder ``out`` and record file ``record``, and the outputs asked for."""

    id: str
    kind: str
    problem: str
    out: str
    record: str
    plots: bool
    retime: bool


def run_case(task: CaseTask, warm: dict | None = None) -> dict:
    """Run one case; ``warm`` the record of the case it continues from (its folder seeds the solve when that case
    was solved). Returns the record (also written to ``task.record``)."""
    t0 = time.perf_counter()
    kind = KINDS[task.kind]
    out = Path(task.out)
    # the case it continues from sits beside this one (records name folders relative to the campaign folder,
    # which may have moved since)
    warm_dir = (str(Path(task.out).parent / warm["case"]) if warm and warm.get("status") in ("verified", "unverified")
                else None)
    log = io.StringIO()
    status, message = "verified", ""
    try:
        with contextlib.redirect_stdout(log):
            kind.run(task.problem, str(out), task.plots, task.retime, warm_dir)
    except VerificationError as exc:
        status, message = "unverified", str(exc)
    except CrabsterError as exc:  # a solver failure (IPOPT's status, the binding rows) or a bad input
        status, message = "failed", str(exc)
    except KeyboardInterrupt:
        raise
    except Exception as exc:  # noqa: BLE001 (a case's bug is recorded with the others, it must not stop them)
        status, message = "error", f"{type(exc).__name__}: {exc}"
    figures = {}
    if status in ("verified", "unverified"):
        try:
            figures = kind.figures(out)
        except (OSError, ValueError, KeyError) as exc:
            status, message = "error", f"cannot read the case's results: {exc}"
    if status == "verified" and figures.get("verified") is False:  # a study with an unconverged optimisation
        status = "unverified"
        message = f"{figures.get('unconverged_runs', 'some')} optimisation(s) of the study did not converge"
    versions = figures.pop("versions", {})
    figures.pop("verified", None)  # the status says it
    rec = {"case": task.id, "status": status, "verified": status == "verified", "message": message, **figures,
           "wall_time_s": time.perf_counter() - t0, "finished_at": time.time(),
           "worker": f"{socket.gethostname()}:{os.getpid()}",
           "folder": f"cases/{task.id}" if status in ("verified", "unverified") else None,
           "versions": versions, "warm_start_from": (warm or {}).get("case") if warm_dir else None}
    write_text_atomic(task.record, json.dumps(rec, indent=1, sort_keys=True) + "\n")
    return rec


def lost_record(task: CaseTask, message: str) -> dict:
    """The record of a case whose worker died on every attempt (written by the client)."""
    rec = {"case": task.id, "status": "lost", "verified": False, "message": message, "wall_time_s": float("nan"),
           "worker": None, "folder": None, "versions": {}, "warm_start_from": None}
    write_text_atomic(task.record, json.dumps(rec, indent=1, sort_keys=True) + "\n")
    return rec
