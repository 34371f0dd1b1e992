"""``gait``: walking gaits on the seabed in a current."""

from __future__ import annotations

from crabster_plan.commands.common import check_output_dir
from crabster_plan.gait.problem import load_gait_problem
from crabster_plan.gait.run import run_gait
from crabster_plan.motion.export import export_formats


def cmd_gait(args) -> int:
    formats = export_formats(args.format)
    load_gait_problem(args.problem, intervals=args.intervals)  # the file and --intervals, before any work
    check_output_dir(args.output)
    run_gait(args.problem, args.output, plots=not args.no_plots, baseline=not args.no_baseline,
             endurance_study=not args.no_endurance, verbose=args.verbose, progress=not args.quiet,
             intervals=args.intervals, formats=formats)
    return 0
