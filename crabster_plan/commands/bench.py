"""``bench``: the speed benchmarks, written to ``results/``."""

from __future__ import annotations

from pathlib import Path

from crabster_plan.bench.core import run_bench
from crabster_plan.commands.common import (
    check_output_dir,
)
from crabster_plan.io.errors import InputError


def cmd_bench(args) -> int:
    if args.repeats < 1 or args.repeats > 1000:
        raise InputError(None, "--repeats", f"expected a number of timed runs from 1 to 1000, got {args.repeats}")
    check_output_dir(args.output)
    run_bench(args.what, Path(args.output), repeats=args.repeats, quick=args.quick)
    return 0
