"""Export of a planned (and verified) trajectory: CSV, NPZ and JSON metadata, all written atomically.

Files in the output folder (``<name>`` the problem's name):

``trajectory.csv``   time and, per named joint, ``q [rad]``, ``qd [rad/s]``, ``qdd [rad/s^2]``, ``tau [N m]`` and
                     its breakdown (drag, lift, inertial ``M qdd + C qd``, gravity-buoyancy), plus the power the
                     water takes, at the controller rate (``dt``) or on the verification grid
``trajectory.npz``   the same arrays, and the collocation points (``knot_*``) for warm starts
``solution.json``    metadata: problem file and its SHA-256, package versions, solver status, iterations,
                     objective and its terms, timings, verification figures, pass/fail

``trajectory.ros2.yaml`` the trajectory as a ROS 2 ``trajectory_msgs/msg/JointTrajectory`` (``ros2 topic pub``)
``trajectory.mcap``  the same message in an MCAP file (:mod:`crabster_plan.motion.ros`)

Which of them are written is the ``formats`` list (``--format``; default CSV, NPZ and JSON). A trajectory that
fails verification is written as ``trajectory_UNVERIFIED.*`` (and its message says UNVERIFIED) with
``"verified": false`` in the JSON, so nothing downstream can take it for a good one.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from crabster_plan.io.errors import InputError
from crabster_plan.model.compiled import version_info
from crabster_plan.model.hydrodynamics import RECOMMENDED
from crabster_plan.model.leg_model import LegModel
from crabster_plan.motion.export import (
    DEFAULT_FORMATS,
    csv_text,
    message_of,
    model_outputs,
    outputs_of,
    write_trajectory,
)
from crabster_plan.motion.ros import controller_joint_names, topic_of
from crabster_plan.motion.trajectory import Trajectory
from crabster_plan.plan.problem import PlanProblem
from crabster_plan.plan.verify import Verification


def sample_outputs(problem: PlanProblem, traj: Trajectory, model: LegModel | None = None
                   ) -> dict[str, np.ndarray]:
    """Arrays of the export on the trajectory's own samples: q, qd, qdd and the torque terms (exact model)."""
    model = model or LegModel(problem.robot, problem.leg, RECOMMENDED, water=problem.water)
    return model_outputs(model, traj, problem.environment.flow, problem.environment.gravity)


def verification_outputs(problem: PlanProblem, verification: Verification) -> dict[str, np.ndarray]:
    """The same arrays on the verification grid, from the terms the verification already evaluated."""
    v = verification
    return outputs_of(problem.leg, Trajectory(v.t, v.q, v.qd, v.qdd, problem.leg.joint_names), v.terms)


def export(problem: PlanProblem, traj: Trajectory, verification: Verification, out_dir: str | Path,
           dt: float | None = None, solution=None, extra: dict | None = None,
           formats: Sequence[str] = DEFAULT_FORMATS) -> dict[str, Path]:
    """Write the trajectory (resampled every ``dt`` [s] if given, else the problem's ``output.dt_s``, else the
    verification grid) and its metadata into ``out_dir`` in ``formats``; returns the paths written."""
    dt = dt if dt is not None else problem.dt
    if dt is not None:
        samples = traj.resample(dt)
        arrays = sample_outputs(problem, samples)
    else:
        arrays = verification_outputs(problem, verification)
        samples = Trajectory(arrays["t"], arrays["q"], arrays["qd"], arrays["qdd"], traj.joint_names)
    npz = dict(arrays)
    npz.update({"knot_t": traj.t, "knot_q": traj.q, "knot_qd": traj.qd, "knot_qdd": traj.qdd,
                "joint_names": np.array(traj.joint_names)})
    meta = {"problem": problem.name, "problem_file": problem.file, "problem_sha256": problem.file_sha256,
            "robot": problem.robot.name, "leg": problem.leg.name, "joints": list(traj.joint_names),
            "versions": version_info(), "verified": verification.passed,
            "export_dt_s": dt, "samples": int(samples.t.size), "duration_s": traj.duration,
            "verification": verification.summary()}
    if solution is not None:
        meta["solver"] = {"status": solution.status, "success": solution.success,
                          "iterations": solution.iterations, "objective": solution.objective,
                          "terms_nlp_model": solution.terms, "build_time_s": solution.build_time,
                          "solve_time_s": solution.solve_time, "scheme": solution.scheme.name,
                          "intervals": problem.intervals, "nlp_quadrature": problem.quadrature.label,
                          "smoothing_eps_m_s": problem.eps}
    if extra:
        meta.update(extra)
    return write_trajectory(out_dir, "trajectory", verification.passed, formats,
                            table=csv_text(traj.joint_names, arrays), arrays=npz,
                            message=message_of(arrays, controller_joint_names(problem.robot, problem.leg.name)),
                            topic=topic_of(problem.robot.name),
                            metadata={"problem": problem.name, "robot": problem.robot.name, "leg": problem.leg.name,
                                      "trajectory": "plan"},
                            json_file=("solution.json", meta))


def export_retimed(model: LegModel, result, flow, gravity, out_dir: str | Path, dt: float | None = None,
                   meta: dict | None = None, formats: Sequence[str] = DEFAULT_FORMATS) -> dict[str, Path]:
    """Write a retimed trajectory (:class:`crabster_plan.motion.retime.RetimeResult`) like :func:`export`:
    ``retimed.*`` (``retimed_UNVERIFIED.*`` when its check fails) and ``retimed.json``."""
    traj = result.trajectory
    samples = traj.resample(dt) if dt else Trajectory(traj.t, traj.q, traj.qd, traj.qdd, traj.joint_names)
    arrays = model_outputs(model, samples, flow, gravity)
    npz = dict(arrays)
    npz.update({"path_s": result.s, "path_sd": result.sd, "path_sdd": result.sdd,
                "joint_names": np.array(traj.joint_names)})
    info = {"robot": model.robot.name, "leg": model.leg.name, "joints": list(traj.joint_names),
            "versions": version_info(), "verified": bool(result.valid),
            "export_dt_s": dt, "samples": int(samples.t.size), "retime": result.summary(),
            "durations_per_iteration_s": list(result.durations)}
    if meta:
        info.update(meta)
    return write_trajectory(out_dir, "retimed", bool(result.valid), formats,
                            table=csv_text(traj.joint_names, arrays), arrays=npz,
                            message=message_of(arrays, controller_joint_names(model.robot, model.leg.name)),
                            topic=topic_of(model.robot.name),
                            metadata={"robot": model.robot.name, "leg": model.leg.name, "trajectory": "retimed",
                                      **({"problem": meta["problem_name"]} if meta and "problem_name" in meta
                                         else {})},
                            json_file=("retimed.json", info))


def load_warm_start(path: str | Path) -> dict[str, np.ndarray]:
    """Collocation points of a previous export (its NPZ, or its folder) for :meth:`Transcription.solve`."""
    p = Path(path)
    if p.is_dir():
        cands = [p / "trajectory.npz", p / "trajectory_UNVERIFIED.npz"]
        p = next((c for c in cands if c.exists()), cands[0])

    try:
        with np.load(p) as z:
            return {"t": z["knot_t"], "q": z["knot_q"], "qd": z["knot_qd"], "qdd": z["knot_qdd"]}
    except (OSError, KeyError, ValueError) as exc:
        raise InputError(str(p), None, f"expected a trajectory NPZ written by crabster-plan solve ({exc})") from None
