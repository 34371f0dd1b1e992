"""``torque``, ``dynamics``, ``fk``, ``ik``, ``mjcf``, ``urdf``: one leg's model at given states, the points of a
posture and the posture of a foot position, and the MJCF and URDF exports."""

from __future__ import annotations

import csv
import json
import os
import sys
from pathlib import Path

import casadi as ca
import numpy as np

from crabster_plan.commands.common import (
    angle_scale,
    check_count,
    choose_leg,
    parse_vector,
    read_states,
)
from crabster_plan.io.errors import InputError, SolveError
from crabster_plan.io.schema import MAX_QUADRATURE_POINTS
from crabster_plan.model.constants import GRAVITY
from crabster_plan.model.environment import Environment
from crabster_plan.model.hydrodynamics import QUADRATURES, Quadrature
from crabster_plan.model.leg_model import FLUID_OUTPUTS, POWER_OUTPUTS, TERM_OUTPUTS, LegModel
from crabster_plan.model.mjcf import export_mjcf
from crabster_plan.model.points import leg_points_body, mid_range, point_labels, solve_foot_ik
from crabster_plan.model.robot_file import load_robot
from crabster_plan.model.urdf import export_urdf, sidecar_path


def _load_leg(args):
    robot = load_robot(args.robot)
    return robot, choose_leg(robot, args.leg)


def _load_model(args):
    robot, leg = _load_leg(args)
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


def _num(v: float, digits: int = 6) -> str:
    return f"{(0.0 if abs(v) < 1e-12 else v) + 0.0:.{digits}g}"  # no -0 and no 1e-17 of roundoff


def _units(leg, rad: bool) -> tuple[np.ndarray, list[str]]:
    """Per joint: the factor from SI to the command line's units (deg unless --rad; m for prismatic) and the unit."""
    scale = angle_scale(leg, rad)
    return 1 / scale, ["m" if j.type == "prismatic" else "rad" if rad else "deg" for j in leg.joints]


def _fk_document(robot, leg, q: np.ndarray) -> dict:
    """Positions [m] of the frame origins (:func:`point_labels` names), segment end points and foot of ``leg`` at
    ``q`` [rad | m], each in the body frame (``*body_m``) and the leg base frame (``*base_m``)."""
    model = LegModel(robot, leg)
    Rb, pb = np.array(leg.base_rotation), np.array(leg.base_xyz)
    frames = np.array(leg_points_body(model, ca.DM(q), "frames"))
    ends = np.array(leg_points_body(model, ca.DM(q), "all"))[:, leg.dof:]  # after frames 1..n: segment ends

    def point(p: np.ndarray, prefix: str = "") -> dict:
        return {f"{prefix}body_m": [float(v) + 0.0 for v in p],
                f"{prefix}base_m": [float(v) + 0.0 for v in Rb.T @ (p - pb)]}

    segments = []
    c = 0  # the columns of `ends`: start and end of each segment, link by link
    for j in leg.joints:
        for k in range(1, len(j.segments) + 1):
            segments.append({"link": j.name, "index": k, **point(ends[:, c], "start_"),
                             **point(ends[:, c + 1], "end_")})
            c += 2
    return {"robot": robot.name, "leg": leg.name, "joint_names": list(leg.joint_names), "q": [float(v) for v in q],
            "base": {"xyz_m": list(leg.base_xyz), "rotation": [list(r) for r in leg.base_rotation]},
            "frames": [{"name": nm, **point(frames[:, i])} for i, nm in enumerate(point_labels(leg, "frames"))],
            "segments": segments, "foot": point(frames[:, -1])}


def cmd_fk(args) -> int:
    """Body-frame (and leg base frame) positions [m] of the frame origins, segment end points and foot at ``--q``."""
    robot, leg = _load_leg(args)
    q = parse_vector(args.q, "--q", leg.dof) * angle_scale(leg, args.rad)
    doc = _fk_document(robot, leg, q)
    if args.json:
        print(json.dumps(doc, indent=2))
        return 0
    to_unit, units = _units(leg, args.rad)
    shown = ", ".join(f"{nm} {_num(v * f)} {u}" for nm, v, f, u in zip(leg.joint_names, q, to_unit, units, strict=True))
    print(f"{robot.name} / {leg.name} at {shown}")
    print(f"  points [m]: body frame (leg base frame, the base at {', '.join(_num(v) for v in leg.base_xyz)} m in the "
          "body)")
    print(f"  {'point':<28}{'x':>11}{'y':>11}{'z':>11}   {'x_base':>10}{'y_base':>10}{'z_base':>10}")
    rows = [(f"frame {i} ({f['name']})", f["body_m"], f["base_m"]) for i, f in enumerate(doc["frames"])]
    for sg in doc["segments"]:
        rows += [(f"{sg['link']} segment {sg['index']} {e}", sg[f"{e}_body_m"], sg[f"{e}_base_m"])
                 for e in ("start", "end")]
    rows.append(("foot", doc["foot"]["body_m"], doc["foot"]["base_m"]))
    for lab, p, b in rows:
        print(f"  {lab:<28}" + "".join(f"{_num(v):>11}" for v in p) + "   " + "".join(f"{_num(v):>10}" for v in b))
    print(f"  as a plan waypoint: foot_m: [{', '.join(_num(v, 9) for v in doc['foot']['body_m'])}]")
    return 0


def cmd_ik(args) -> int:
    """A posture within the joint limits with the foot at ``--foot`` [m, body frame], or why there is none (exit 3)."""
    robot, leg = _load_leg(args)
    target = parse_vector(args.foot, "--foot", 3)
    lower, upper = leg.position_limits()
    scale = angle_scale(leg, args.rad)
    seed = parse_vector(args.seed, "--seed", leg.dof) * scale if args.seed else mid_range(lower, upper)
    model = LegModel(robot, leg)
    res = solve_foot_ik(model, target, seed, lower, upper)
    to_unit, units = _units(leg, args.rad)
    waypoint = 1 / angle_scale(leg, False)  # q_deg of a problem file: degrees, metres for prismatic joints
    if res.q is None:
        if args.json:
            print(json.dumps({"robot": robot.name, "leg": leg.name, "success": False, "foot_m": target.tolist(),
                              "reason": res.reason, "message": res.message, "ipopt_status": res.status,
                              "joints_outside": list(res.joints_outside),
                              "unlimited_q": None if res.unlimited is None else res.unlimited.tolist(),
                              "nearest_q": res.nearest.tolist(), "nearest_distance_m": res.nearest_distance,
                              "distance_from_base_m": res.distance, "reach_m": list(res.reach)}, indent=2))
        raise SolveError(f"{robot.file}: {leg.name}: no posture puts the foot at "
                         f"({', '.join(_num(v) for v in target)}) m: {res.message}", res.reason)
    q = res.q
    if args.json:
        print(json.dumps({"robot": robot.name, "leg": leg.name, "success": True, "foot_m": target.tolist(),
                          "joint_names": list(leg.joint_names), "q": q.tolist(),
                          "q_deg": (q * waypoint).tolist(), "residual_m": res.residual,
                          "seed": seed.tolist()}, indent=2))
        return 0
    print(f"{robot.name} / {leg.name}: the posture within the joint limits nearest the seed with the foot at "
          f"({', '.join(_num(v) for v in target)}) m, body frame")
    print(f"  {'joint':<16}{'q':>12}  {'limits':>22}  {'seed':>10}")
    for j, v, lo, hi, s0, f, u in zip(leg.joints, q, lower, upper, seed, to_unit, units, strict=True):
        print(f"  {j.name:<16}{_num(v * f):>12}  {f'{_num(lo * f)} to {_num(hi * f)} {u}':>22}  {_num(s0 * f):>10}")
    print(f"  foot error |foot(q) - target|: {res.residual:.3g} m")
    note = ("a plan's foot_m resolves from the middle of the ranges, not from --seed" if args.seed else
            "foot_m resolves to this posture where the problem keeps the robot's joint limits")
    print(f"  as a plan waypoint (task.start, task.goal or task.via[i]; {note}):")
    print(f"    foot_m: [{', '.join(_num(v, 9) for v in target)}]")
    print(f"    q_deg: [{', '.join(_num(v, 9) for v in q * waypoint)}]")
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
