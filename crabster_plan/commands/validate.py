"""``validate``: every problem file read and summarised by its kind's own reader."""

from __future__ import annotations

import os
import sys

from crabster_plan.campaign.spec import expand, load_campaign, validate_cases
from crabster_plan.commands.postures import POSTURE_KINDS, posture_module
from crabster_plan.gait.problem import describe_gait, load_gait_problem
from crabster_plan.io.errors import CrabsterError
from crabster_plan.io.schema import load_yaml
from crabster_plan.plan.problem import describe, load_problem
from crabster_plan.posture import scara as postures
from crabster_plan.stroke.problem import describe_stroke, load_stroke_problem


def cmd_validate(args) -> int:
    failed = 0
    for path in args.problems:  # every file checked and reported, a bad one does not stop the others
        try:
            data = load_yaml(path)
            kind = data.get("kind") if isinstance(data, dict) else None
            if kind == "postures":
                pp = postures.load_problem(path)
                print(f"{path}: ok: posture study {pp.name} ({len(pp.sweeps)} sweeps)")
            elif kind == "stroke":
                print(describe_stroke(load_stroke_problem(path)))
            elif kind == "gait":
                print(describe_gait(load_gait_problem(path)))
            elif kind == "campaign":
                print(describe_campaign(path))
            elif kind in POSTURE_KINDS:
                print(f"{path}: ok: {posture_module(kind).describe(posture_module(kind).load_problem(path))}")
            else:
                print(describe(load_problem(path)))
        except CrabsterError as exc:
            failed += 1
            print(f"crabster-plan: error: {exc}", file=sys.stderr)
    if failed and len(args.problems) > 1:
        print(f"{failed} of {len(args.problems)} files failed validation")
    return 2 if failed else 0


def describe_campaign(path: str) -> str:
    """One line for a campaign file: read, expanded and every distinct case read by its kind's reader (as
    ``crabster-plan campaign`` does before it runs anything)."""
    c = load_campaign(path)
    cases = expand(c)
    validate_cases(c, cases)
    distinct = len({cs.id for cs in cases})
    return (f"{path}: ok: campaign {c.name}: {len(cases)} parameter sets ({c.sampling} over "
            f"{', '.join(a.name for a in c.axes)}), {distinct} distinct {c.kind} cases of {os.path.normpath(c.base)}")
