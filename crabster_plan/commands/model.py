"""``torque``, ``dynamics``, ``mjcf``, ``urdf``: one leg's model at given states, its MJCF and URDF export."""

from __future__ import annotations

import csv
import json
import os
import sys
from pathlib import Path

import numpy as np

from crabster_plan.commands.common import (
    angle_scale,
    check_count,
    choose_leg,
    parse_vector,
    read_states,
)
from crabster_plan.io.errors import InputError
from crabster_plan.io.schema import MAX_QUADRATURE_POINTS
from crabster_plan.model.constants import GRAVITY
from crabster_plan.model.environment import Environment
from crabster_plan.model.hydrodynamics import QUADRATURES, Quadrature
from crabster_plan.model.leg_model import FLUID_OUTPUTS, POWER_OUTPUTS, TERM_OUTPUTS, LegModel
from crabster_plan.model.mjcf import export_mjcf
from crabster_plan.model.robot import load_robot
from crabster_plan.model.urdf import export_urdf, sidecar_path


def _load_model(args):
    robot = load_robot(args.robot)
    leg = choose_leg(robot, args.leg)
    if args.quadrature not in QUADRATURES:
        raise InputError(None, "--quadrature", f"expected one of {', '.join(QUADRATURES)}")

    check_count(args.n, "-n", 1, MAX_QUADRATURE_POINTS, "strips or Gauss points per segment")
    return robot, leg, LegModel(robot, leg, Quadrature(args.quadrature, args.n))


def cmd_torque(args) -> int:
    robot, leg, model = _load_model(args)
    n = leg.dof
    scale = angle_scale(leg, args.rad)
    if args.states:
        if args.q or args.qd:
            raise InputError(None, "--states", "give either --states or --q/--qd, not both")
        q, qd = read_states(args.states, n)
    else:
        if args.q is None or args.qd is None:
            raise InputError(None, "--q/--qd", f"expected --q and --qd with {n} values each (or --states FILE)")
        q = parse_vector(args.q, "--q", n)[:, None]
        qd = parse_vector(args.qd, "--qd", n)[:, None]
    q = q * scale[:, None]
    qd = qd * scale[:, None]
    flow = parse_vector(args.flow, "--flow", 3) if args.flow else Environment.of_robot(robot).flow
    out = model.evaluate_fluid(q, qd, flow, 0.0)
    N = q.shape[1]
    # + 0.0 turns IEEE negative zeros into zeros for printing
    records = [{k: (out[k][:, i] + 0.0).tolist() for k in FLUID_OUTPUTS} for i in range(N)]
    if args.json:
        print(json.dumps(records if args.states else records[0], indent=None if args.states else 2))
        return 0
    if args.states:
        w = csv.writer(sys.stdout, lineterminator="\n")
        names = leg.joint_names
        header = [f"{k}_{nm}" for k in ("tau_drag", "tau_lift", "tau_fluid", "D") for nm in names]
        header += [f"force_body_{a}" for a in "xyz"] + [f"moment_body_{a}" for a in "xyz"]
        w.writerow(header)
        for rec in records:
            w.writerow([f"{v:.10g}" for k in FLUID_OUTPUTS for v in rec[k]])
        return 0
    rec = records[0]
    print(f"{robot.name} / {leg.name}: fluid torques [N m] (torque the water exerts; D = -tau_fluid)")
    print(f"  flow relative to the body (body frame) [m/s]: {', '.join(f'{c:g}' for c in flow)}")
    print(f"  {'joint':<16}{'tau_drag':>14}{'tau_lift':>14}{'tau_fluid':>14}{'D':>14}")
    for i, nm in enumerate(leg.joint_names):
        print(f"  {nm:<16}" + "".join(f"{rec[k][i]:>14.6g}" for k in ("tau_drag", "tau_lift", "tau_fluid", "D")))
    print("  net hydrodynamic force on the leg, body frame [N]:   "
          + ", ".join(f"{v:.6g}" for v in rec["force_body"]))
    print("  net hydrodynamic moment about the body origin [N m]: "
          + ", ".join(f"{v:.6g}" for v in rec["moment_body"]))
    return 0


def cmd_dynamics(args) -> int:
    robot, leg, model = _load_model(args)
    n = leg.dof
    scale = angle_scale(leg, args.rad)
    q = parse_vector(args.q, "--q", n) * scale
    qd = parse_vector(args.qd, "--qd", n) * scale
    qdd = parse_vector(args.qdd, "--qdd", n) * scale
    flow = parse_vector(args.flow, "--flow", 3) if args.flow else Environment.of_robot(robot).flow
    gravity = parse_vector(args.gravity, "--gravity", 3) if args.gravity else np.array(GRAVITY)
    out = model.evaluate_terms(q, qd, qdd, flow, gravity, 0.0)
    M = np.array(model.mass_matrix(q)[0])
    power = [float(v) + 0.0 for v in model.power(q, qd, qdd, flow, gravity, 0.0)]
    rec = {k: (out[k] + 0.0).tolist() for k in TERM_OUTPUTS}
    rec["M"] = M.tolist()
    rec["power"] = dict(zip(POWER_OUTPUTS, power, strict=True))
    if args.json:
        print(json.dumps(rec, indent=2))
        return 0
    print(f"{robot.name} / {leg.name}: tau = M qdd + C qd + A + D + G [N m] (A: added mass in the relative flow)")
    cols = ("tau", "inertial", "coriolis", "added_flow", "D", "G")
    print(f"  {'joint':<16}" + "".join(f"{c:>13}" for c in cols))
    for i, nm in enumerate(leg.joint_names):
        print(f"  {nm:<16}" + "".join(f"{rec[c][i]:>13.6g}" for c in cols))
    print("  power [W]: actuator {actuator:.6g}, water {water:.6g}, dT/dt {kinetic_rate:.6g}, "
          "dV/dt {potential_rate:.6g}, added mass in the flow {added_flow:.6g}".format(**rec["power"]))
    return 0


def cmd_mjcf(args) -> int:
    robot = load_robot(args.robot)
    legs = [robot.leg(args.leg).name] if args.leg else None
    try:
        path = export_mjcf(robot, args.output, legs)
    except ValueError as exc:
        raise InputError(args.robot, None, str(exc)) from None
    except OSError as exc:
        raise InputError(args.output, None, f"cannot write the MJCF file ({exc.strerror})") from None
    print(f"wrote {path}")
    return 0


def _check_output_file(out: str, suffix: str) -> Path:
    """Refuse, before any work, an output file without ``suffix``, naming a folder, or in a place that does not
    exist or cannot be written."""
    p = Path(out)
    key = f"-o {out}"
    if p.suffix.lower() != suffix:
        raise InputError(None, key, f"expected a {suffix} file name (the sidecar is written next to it)")
    for q in (p, sidecar_path(p)):
        if q.is_dir():
            raise InputError(None, key, f"expected a file, but {q} is a folder")
    parent = p.parent if str(p.parent) else Path(".")
    if not parent.is_dir():
        raise InputError(None, key, f"the folder {parent} does not exist")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise InputError(None, key, f"cannot write in {parent}")
    return p


def cmd_urdf(args) -> int:
    out = _check_output_file(args.output, ".urdf")
    robot = load_robot(args.robot)
    legs = [robot.leg(args.leg).name] if args.leg else None
    try:
        paths = export_urdf(robot, out, legs)
    except OSError as exc:
        raise InputError(args.output, None, f"cannot write the URDF file ({exc.strerror})") from None
    print(f"wrote {paths[0]} and its hydrodynamic sidecar {paths[1]}")
    return 0
