"""``postures``: the posture studies (``kind: postures``, ``leg_postures``, ``stance``)."""

from __future__ import annotations

from crabster_plan.commands.common import check_output_dir, workers_of
from crabster_plan.io.schema import load_yaml
from crabster_plan.posture import leg, scara, stance_problem

POSTURE_KINDS = ("postures", "leg_postures", "stance")


def posture_module(kind: str):
    return {"postures": scara, "leg_postures": leg, "stance": stance_problem}[kind]


def cmd_postures(args) -> int:
    data = load_yaml(args.problem)
    kind = data.get("kind", "postures") if isinstance(data, dict) else "postures"
    workers = workers_of(args)
    check_output_dir(args.output)
    # an unknown kind is reported by the postures study's own reader, which names the key and the choices
    posture_module(kind if kind in POSTURE_KINDS else "postures").run(args.problem, args.output,
                                                                        workers=workers)
    return 0
