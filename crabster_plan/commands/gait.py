"""``gait``: walking gaits on the seabed in a current."""

from __future__ import annotations

from crabster_plan.commands.common import check_output_dir
from crabster_plan.gait.problem import load_gait_problem
from crabster_plan.gait.run import run_gait, run_gaits
from crabster_plan.motion.export import export_formats


def cmd_gait(args) -> int:
    formats = export_formats(args.format)
    for path in args.problems:  # every file and --intervals, before any work
        load_gait_problem(path, intervals=args.intervals)
    check_output_dir(args.output)
    kw = dict(plots=not args.no_plots, baseline=not args.no_baseline, endurance_study=not args.no_endurance,
              verbose=args.verbose, progress=not args.quiet, intervals=args.intervals, formats=formats)
    if len(args.problems) == 1:
        run_gait(args.problems[0], args.output, **kw)
    else:
        run_gaits(args.problems, args.output, **kw)
    return 0
