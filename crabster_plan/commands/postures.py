"""``postures``: the posture studies (``kind: postures``, ``leg_postures``, ``stance``)."""

from __future__ import annotations

import os

from crabster_plan.commands.common import (
    check_output_dir,
)
from crabster_plan.io.errors import InputError
from crabster_plan.io.schema import load_yaml
from crabster_plan.posture import leg, scara, stance_problem

POSTURE_KINDS = ("postures", "leg_postures", "stance")


def posture_module(kind: str):
    return {"postures": scara, "leg_postures": leg, "stance": stance_problem}[kind]


def cmd_postures(args) -> int:
    data = load_yaml(args.problem)
    kind = data.get("kind", "postures") if isinstance(data, dict) else "postures"
    workers = (os.cpu_count() or 1) if args.workers is None else args.workers
    if workers < 1 or workers > 256:
        raise InputError(None, "--workers", f"expected a number of processes from 1 to 256, got {workers}")
    check_output_dir(args.output)
    # an unknown kind is reported by the postures study's own reader, which names the key and the choices
    posture_module(kind if kind in POSTURE_KINDS else "postures").run(args.problem, args.output,
                                                                        workers=workers)
    return 0
