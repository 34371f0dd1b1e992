"""``stroke``: swimming strokes."""

from __future__ import annotations

from crabster_plan.commands.common import (
    check_output_dir,
)
from crabster_plan.motion.export import export_formats
from crabster_plan.stroke.problem import load_stroke_problem
from crabster_plan.stroke.run import run_strokes


def cmd_stroke(args) -> int:
    formats = export_formats(args.format)
    for path in args.problems:  # every file, with the --intervals override, checked before any work
        load_stroke_problem(path, intervals=args.intervals)
    check_output_dir(args.output)
    run_strokes(args.problems, args.output, plots=not args.no_plots, retime=not args.no_retime,
                progress=not args.quiet, intervals=args.intervals, formats=formats)
    return 0
