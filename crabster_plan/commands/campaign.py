"""``campaign``: many cases of one problem on Dask, resumable, with one results table."""

from __future__ import annotations

import re

from crabster_plan.campaign.run import run_campaign
from crabster_plan.io.errors import InputError


def cmd_campaign(args) -> int:
    if args.workers is not None and args.scheduler is not None:
        raise InputError(None, "--workers", "give either --workers (a local cluster) or --scheduler (an existing one)")
    if args.workers is not None and (isinstance(args.workers, bool) or args.workers < 1):
        raise InputError(None, "--workers", f"expected a whole number >= 1, got {args.workers}")
    if args.scheduler is not None and not re.fullmatch(r"([a-z]+://)?[\w.\-\[\]:]+:\d+", args.scheduler):
        raise InputError(None, "--scheduler", f"expected a Dask scheduler address such as tcp://HOST:8786, got "
                         f"{args.scheduler!r}")
    res = run_campaign(args.campaign, args.output, workers=args.workers, scheduler=args.scheduler,
                       progress=not args.quiet)
    rows = res.rows()
    bad = sum(not r["verified"] for r in rows)
    print(f"  {len(rows)} parameter sets, {len({r['case'] for r in rows})} cases ({len(res.computed)} computed now), "
          f"{bad} not verified; wrote {res.folder}/results.parquet, results.csv, summary.md")
    return 0
