"""``crabster-plan campaign``: many cases of one problem on Dask, resumable, collected into one results table.

The campaign folder ``DIR``::

    campaign.json          the campaign's name, file and case ids (a folder of another campaign is refused)
    inputs/<id>/           each case's resolved problem.yaml and robot.yaml
    cases/<id>/            each case's usual output folder (written atomically by its kind's run)
    records/<id>.json      each case's record: status, key figures, times, worker, versions
    results.parquet, results.csv   one row per parameter set: the parameters, the case id and its record
    summary.md, *.png      the summary and figures chosen by the parameters' shape

A case is computed once: a later run of the same command skips every case whose record says verified (resume);
the other statuses (unverified, failed, error, lost) are tried again. A case's folder and record are each
written atomically, so an interrupted run (Ctrl-C, a killed machine) leaves only whole cases; the table, the
summary and the figures are rewritten together at the end of a complete run and stay as they were otherwise.
"""

from __future__ import annotations

import json
import math
import os
import shutil
import statistics
import sys
import time
from dataclasses import dataclass
from pathlib import Path

from crabster_plan.campaign.case import CaseTask, lost_record, run_case
from crabster_plan.campaign.kinds import KINDS, pareto_front
from crabster_plan.campaign.spec import Campaign, Case, expand, load_campaign, validate_cases, write_case_inputs
from crabster_plan.io.atomic import phase, write_atomic, write_files_atomic, write_text_atomic
from crabster_plan.io.errors import InputError
from crabster_plan.io.jobs import dask_client
from crabster_plan.io.progress import ProgressBar

TIMING_COLUMNS = ("wall_time_s", "solve_time_s", "worker", "computed_in_this_run")


@dataclass
class CampaignResult:
    campaign: Campaign
    cases: list[Case]
    records: dict  # case id -> record
    computed: list[str]  # ids computed by this run
    seconds: float
    folder: Path

    def rows(self) -> list[dict]:
        """One row per parameter set (the table's rows, in the campaign's order)."""
        metrics = KINDS[self.campaign.kind].metrics
        out = []
        for cs in self.cases:
            rec = self.records.get(cs.id, {})
            row = {"row": cs.index, "case": cs.id, **{k: _cell(v) for k, v in cs.values.items()},
                   "kind": self.campaign.kind, "status": rec.get("status", "missing"),
                   "verified": bool(rec.get("verified", False)),
                   # paths inside the campaign folder relative to it (the folder may move; workers saw it absolute)
                   "message": rec.get("message", "").replace(f"{self.folder.absolute()}/", "")}
            for m in metrics:
                row[m] = rec.get(m, math.nan)
            vers = rec.get("versions", {}) or {}
            row.update({"wall_time_s": rec.get("wall_time_s", math.nan), "worker": rec.get("worker") or "",
                        "computed_in_this_run": cs.id in self.computed,
                        "crabster_plan": vers.get("crabster_plan", ""), "casadi": vers.get("casadi", ""),
                        "python": vers.get("python", "")})
            out.append(row)
        return out


def _cell(v):
    return json.dumps(v) if isinstance(v, list | dict) else v


def check_campaign_folder(out: Path, name: str) -> None:
    """Before any work: ``out`` is new, empty, or this campaign's folder; its place can be written."""
    if out.exists() and not out.is_dir():
        raise InputError(str(out), None, "expected a campaign folder; this is a file")
    if out.is_dir() and any(out.iterdir()):
        meta = out / "campaign.json"
        if not meta.is_file():
            raise InputError(str(out), None, "is not a campaign folder (no campaign.json) and not empty: refusing "
                             "to write into it; choose a new or empty output folder")
        try:
            had = json.loads(meta.read_text()).get("name")
        except (OSError, ValueError):
            had = None
        if had != name:
            raise InputError(str(out), None, f"holds the campaign {had!r}, not {name!r}: choose another folder")
    parent = out if out.is_dir() else out.parent
    while not parent.exists() and parent != parent.parent:
        parent = parent.parent
    if not os.access(parent, os.W_OK | os.X_OK):
        raise InputError(str(out), None, f"cannot write here ({parent} is not a writable folder)")


def prepare(path: str | Path, out_dir: str | Path) -> tuple[Campaign, list[Case], Path]:
    """Read the campaign, expand and validate every case, check the folder: everything before any work."""
    c = load_campaign(path)
    cases = expand(c)
    validate_cases(c, cases)
    out = Path(out_dir)
    check_campaign_folder(out, c.name)
    return c, cases, out


def _task(c: Campaign, out: Path, cs: Case) -> CaseTask:
    return CaseTask(cs.id, c.kind, str((out / "inputs" / cs.id / "problem.yaml").absolute()),
                    str((out / "cases" / cs.id).absolute()), str((out / "records" / f"{cs.id}.json").absolute()),
                    c.plots, c.retime)


def _done_records(out: Path, ids: list[str]) -> dict:
    """Records of the cases a previous run finished and verified (their folder present)."""
    done = {}
    for cid in ids:
        rp = out / "records" / f"{cid}.json"
        try:
            rec = json.loads(rp.read_text())
        except (OSError, ValueError):
            continue
        if rec.get("status") == "verified" and (out / "cases" / cid).is_dir():
            done[cid] = rec
    return done


class _Progress:
    """Cases done / failed / running with an ETA: a tqdm bar on a terminal, one line per finished case when piped."""

    def __init__(self, total: int, label: str, workers: int, show: bool) -> None:
        self.total, self.label, self.workers, self.show = total, label, workers, show
        self.done = self.failed = 0
        self.t0 = time.perf_counter()
        self.bar = ProgressBar(total, label, "case", show).bar  # tqdm on a terminal, None when piped

    def update(self, rec: dict) -> None:
        self.done += 1
        self.failed += rec["status"] != "verified"
        running = min(self.workers, self.total - self.done)
        if self.bar is not None:
            self.bar.set_postfix_str(f"failed {self.failed}, running {running}")
            self.bar.update(1)
        elif self.show:
            el = time.perf_counter() - self.t0
            eta = el / self.done * (self.total - self.done)
            print(f"{self.label}: {self.done}/{self.total} cases done, {self.failed} failed, {running} running, "
                  f"ETA {eta:.0f} s (case {rec['case']}: {rec['status']})", file=sys.stderr, flush=True)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


def run_campaign(path: str | Path, out_dir: str | Path, workers: int | None = None, scheduler: str | None = None,
                 progress: bool = True, serial: bool = False) -> CampaignResult:
    """Run a campaign file into ``out_dir`` (module docstring): every case validated first, the verified cases of
    an earlier run kept, the others computed on Dask (a ``LocalCluster`` of ``workers`` processes, or the cluster
    at ``scheduler``; ``serial``: in this process, one after the other), then the table, summary and figures."""
    t0 = time.perf_counter()
    c, cases, out = prepare(path, out_dir)
    ids = list(dict.fromkeys(cs.id for cs in cases))
    first = {}
    for cs in cases:
        first.setdefault(cs.id, cs)
    for sub in ("inputs", "cases", "records"):
        (out / sub).mkdir(parents=True, exist_ok=True)
    write_text_atomic(out / "campaign.json", json.dumps({"name": c.name, "file": c.file, "kind": c.kind,
                                                         "base": str(c.base), "cases": ids}, indent=1) + "\n")
    for cid in ids:
        write_case_inputs(first[cid], out / "inputs" / cid)
    records = _done_records(out, ids)
    todo = [cid for cid in ids if cid not in records]
    nw = 1 if serial else (workers or os.cpu_count() or 1)
    phase(f"{c.name}: {len(cases)} parameter sets, {len(ids)} distinct cases: {len(records)} done earlier, "
          f"{len(todo)} to compute" + ("" if serial or not todo else
                                        f" on {scheduler or f'{nw} local Dask worker(s)'}"), progress)
    bar = _Progress(len(todo), c.name, nw, progress)
    try:
        if serial:
            for cid in todo:
                rec = run_case(_task(c, out, first[cid]), _warm_of(c, cases, first[cid], records))
                records[cid] = rec
                bar.update(rec)
        elif todo:
            _run_on_dask(c, cases, first, todo, out, records, bar, nw, scheduler)
    finally:
        bar.close()
    res = CampaignResult(c, cases, records, todo, time.perf_counter() - t0, out)
    write_results(res)
    _prune(out, ids)
    return res


def _warm_of(c: Campaign, cases: list[Case], cs: Case, records: dict):
    if cs.warm_from is None:
        return None
    return records.get(cases[cs.warm_from].id)


def _run_on_dask(c: Campaign, cases: list[Case], first: dict, todo: list[str], out: Path, records: dict, bar,
                 workers: int, scheduler: str | None) -> None:
    from distributed import as_completed
    from distributed.client import FutureCancelledError

    with dask_client(workers, scheduler) as client:
        futures, task_of = {}, {}
        for cid in todo:  # the campaign's order: a warm start's source is submitted before its follower
            cs = first[cid]
            warm = None
            if cs.warm_from is not None:
                src = cases[cs.warm_from].id
                warm = futures.get(src, records.get(src))
            task = _task(c, out, cs)
            fut = client.submit(run_case, task, warm, key=f"case-{cid}-{os.getpid()}", pure=False)
            futures[cid], task_of[fut.key] = fut, (cid, task)
        try:
            for fut in as_completed(list(futures.values())):
                cid, task = task_of[fut.key]
                try:
                    rec = fut.result()
                except (FutureCancelledError, KeyboardInterrupt):
                    raise
                except Exception as exc:  # noqa: BLE001 (KilledWorker and the like: the case is lost, not the run)
                    rec = lost_record(task, f"{type(exc).__name__}: {exc}")
                records[cid] = rec
                bar.update(rec)
        finally:
            client.cancel(list(futures.values()))


def _prune(out: Path, ids: list[str]) -> None:
    """After a complete run the folder holds this campaign only: inputs, cases and records of ids that are no
    longer cases (an edited campaign) are removed."""
    keep = set(ids)
    for sub, suffix in (("inputs", ""), ("cases", ""), ("records", ".json")):
        for p in (out / sub).iterdir():
            cid = p.name[:-len(suffix)] if suffix and p.name.endswith(suffix) else p.name
            if cid not in keep and not p.name.startswith("."):
                if p.is_dir():
                    shutil.rmtree(p, ignore_errors=True)
                else:
                    p.unlink(missing_ok=True)


# ---- the table, the summary, the figures -------------------------------------------------------------------
def write_results(res: CampaignResult) -> list[Path]:
    """``results.parquet``, ``results.csv``, ``summary.md`` and the figures, replaced together."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    rows = res.rows()
    cols = list(rows[0]) if rows else []
    table = pa.table({k: [r[k] for r in rows] for k in cols})
    out = res.folder
    write_atomic(out / "results.parquet", lambda p: pq.write_table(table, str(p)))
    from crabster_plan.campaign import plots  # matplotlib only where the figures are drawn

    figs = plots.summary_figures(res.campaign, rows, out)
    texts = {out / "results.csv": _csv(rows, cols), out / "summary.md": summary_markdown(res, rows, figs)}
    write_files_atomic(texts)
    return [out / "results.parquet", *texts, *figs]


def _csv(rows: list[dict], cols: list[str]) -> str:
    import csv
    import io

    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=cols, lineterminator="\n")
    w.writeheader()
    for r in rows:
        w.writerow({k: (f"{v:.10g}" if isinstance(v, float) else v) for k, v in r.items()})
    return buf.getvalue()


def _fmt(v) -> str:
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, float):
        return "" if math.isnan(v) else f"{v:.4g}"
    return str(v)


def summary_markdown(res: CampaignResult, rows: list[dict], figs: list[Path]) -> str:
    c = res.campaign
    kind = KINDS[c.kind]
    axes = [a.name for a in c.axes]
    counts = {}
    for r in rows:
        counts[r["status"]] = counts.get(r["status"], 0) + 1
    distinct = len({r["case"] for r in rows})
    walls = [rec["wall_time_s"] for rec in res.records.values()
             if isinstance(rec.get("wall_time_s"), float) and math.isfinite(rec["wall_time_s"])]
    case_seconds = sum(walls)
    median = statistics.median(walls) if walls else math.nan
    workers = len({rec.get("worker") for rec in res.records.values() if rec.get("worker")})
    lines = [f"# Campaign {c.name}", ""]
    if c.description:
        lines += [c.description, ""]
    lines += [f"Base problem `{os.path.normpath(c.base)}` (kind {c.kind}); {c.sampling} over {', '.join(axes)}: "
              f"{len(rows)} parameter sets, {distinct} distinct cases. Statuses: "
              + ", ".join(f"{k} {v}" for k, v in sorted(counts.items())) + ".", "",
              f"This run computed {len(res.computed)} case(s) and kept {distinct - len(res.computed)} from an earlier "
              f"run, in {res.seconds:.1f} s wall-clock; the cases' own run times add up to {case_seconds:.1f} s "
              f"(median {_fmt(median)} s per case) on {workers} worker process(es). Re-running the same command "
              "resumes: verified cases are not computed again.", ""]
    shown = [m for m in c.metrics]
    lines += ["## Cases", "", "| " + " | ".join(["row", *axes, "status", *shown, "case"]) + " |",
              "|" + "---|" * (len(axes) + len(shown) + 3)]
    for r in rows:
        lines.append("| " + " | ".join([str(r["row"]), *(_fmt(r[a]) for a in axes), r["status"],
                                        *(_fmt(r[m]) for m in shown), f"`{r['case']}`"]) + " |")
    ok = [r for r in rows if r["verified"]]
    if ok:
        lines += ["", "## Best verified case per metric", ""]
        for m in shown:
            vals = [r for r in ok if isinstance(r[m], float) and not math.isnan(r[m])]
            if not vals:
                continue
            best = (max if m in kind.larger_is_better else min)(vals, key=lambda r: r[m])
            lines.append(f"- {m}: {_fmt(best[m])} at " + ", ".join(f"{a} = {_fmt(best[a])}" for a in axes)
                         + f" (row {best['row']})")
    if c.pareto:
        front = pareto_front(ok, c.pareto, kind.larger_is_better)
        lines += ["", f"## Pareto front of {c.pareto[0]} and {c.pareto[1]}", "",
                  f"{len(front)} of {len(ok)} verified parameter sets are not dominated: "
                  + "; ".join(f"row {r['row']} ({_fmt(r[c.pareto[0]])}, {_fmt(r[c.pareto[1]])})" for r in front)]
    bad = [r for r in rows if not r["verified"]]
    if bad:
        lines += ["", "## Cases that did not verify", ""]
        lines += [f"- row {r['row']} (`{r['case']}`, {r['status']}): {r['message'][:300]}" for r in bad]
    if figs:
        lines += ["", "## Figures", ""] + [f"- `{f.name}`" for f in figs]
    lines += ["", "Table: `results.parquet` / `results.csv`; each case's folder under `cases/<case>/`."]
    return "\n".join(lines) + "\n"
