"""Repeatability (issue 12): the same problem gives bit-identical numbers run after run.

Every shipped problem kind is solved twice in one process (a new IPOPT instance each time, so buffers that a
solve left behind are reused) and, where that is cheap, once more with CasADi's virtual machine in a
subprocess (``CRABSTER_PLAN_NO_COMPILE=1``: no compiled code at all); the numbers must agree to the last bit.
This caught IPOPT reading a structurally empty entry of the stroke NLP's objective gradient (the period's):
never written, so IPOPT used whatever its buffer held and the free-period strokes changed from run to run.

Grids are coarse so that the module stays cheap. The subprocess prints every number as ``float.hex``.
"""

from __future__ import annotations

import dataclasses
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from crabster_plan.model.environment import current_from
from crabster_plan.model.leg_model import LegModel
from crabster_plan.model.robot_file import load_robot
from crabster_plan.plan.problem import load_problem
from crabster_plan.plan.transcription import Transcription
from crabster_plan.posture import search as ps
from crabster_plan.posture.stance import StanceConditions, StanceModel, nominal_stance
from crabster_plan.posture.stance_optimise import optimise_stance
from crabster_plan.stroke.problem import load_stroke_problem
from crabster_plan.stroke.transcription import StrokeTranscription

ROOT = Path(__file__).resolve().parent.parent
PROBLEMS = ROOT / "problems"
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))


# ---- each kind: built once, then a solve as a dict of named arrays ------------------------------------------
# Each solve makes a new IPOPT instance on the same transcription (or model), so the buffers of the compiled
# functions that one solve left behind are what the next one starts from.
def plan_numbers(intervals: int = 10):
    p = dataclasses.replace(load_problem(PROBLEMS / "rear_leg_swing.yaml"), intervals=intervals)
    tr = Transcription(p)

    def solve() -> dict:
        sol = tr.solve(progress=False)
        assert sol.success, sol.status
        return {"t": sol.t, "q": sol.q, "qd": sol.qd, "qdd": sol.qdd, "tau": sol.tau, "objective": sol.objective,
                "iterations": sol.iterations}

    return solve


def stroke_numbers(name: str, intervals: int):
    p = dataclasses.replace(load_stroke_problem(PROBLEMS / name), intervals=intervals)
    tr = StrokeTranscription(p)

    def solve() -> dict:
        sol = tr.solve(progress=False)
        assert sol.success, sol.status
        out = {"t": sol.t, "U": sol.U, "objective": sol.objective, "mean_force": sol.mean_force,
               "mean_power": sol.mean_power, "iterations": sol.iterations}
        for leg in sol.q:
            out.update({f"q {leg}": sol.q[leg], f"qd {leg}": sol.qd[leg], f"qdd {leg}": sol.qdd[leg]})
        return out

    return solve


def leg_posture_numbers():
    model = LegModel(load_robot(PROBLEMS / "robots" / "cr6000_rear_leg.yaml"))
    return lambda: _leg_postures(model)


def _leg_postures(model: LegModel) -> dict:
    q_nom = ps.posture(model, (0, 20, -40, 0))
    out = {}
    # the min-max (exchange method) from the nominal seed only and for three exchange rounds (14 s per run to
    # convergence; repeatability needs the rounds, not their end)
    for quantity, c, foot, n_random in (
            ("drag_torque", ps.Conditions(qd_dir=(1.0, 0.0, 0.0, 0.0)), None, 2),
            ("holding_torque", ps.Conditions(flow=(0.0, 0.5, 0.0)), ps.FootConstraint(-0.6, "equal"), 2),
            ("worst_drag", ps.Conditions(), None, 0)):
        res = ps.optimise(model, quantity, c, foot=foot, seeds=q_nom, n_random=n_random, max_exchange=3)
        assert res.runs and (res.optima or quantity == "worst_drag"), quantity
        out[f"{quantity} q"] = np.array([o.q for o in res.optima])
        out[f"{quantity} value"] = np.array([o.value for o in res.optima])
        out[f"{quantity} runs"] = np.array([r["value"] for r in res.runs], float)
    return out


def stance_numbers():
    model = StanceModel(load_robot(PROBLEMS / "robots" / "cr6000.yaml"))
    return lambda: _stance(model)


def _stance(model: StanceModel) -> dict:
    c = StanceConditions(current=tuple(current_from(0.5, 90.0)), friction=0.5, min_normal_force=10.0)
    res = optimise_stance(model, c, "tipover_margin", seeds=[nominal_stance(model, 1.0)])
    s = res.best.stance
    return {"q": s.q, "attitude": np.array([s.roll, s.pitch, s.height]), "value": res.best.value,
            "forces": res.best.report.foot_forces, "iterations": np.array([r["iterations"] for r in res.runs])}


KINDS = {
    "plan": plan_numbers,
    # 20 intervals: 75 IPOPT iterations (214 on 10)
    "stroke_rear_leg": lambda: stroke_numbers("stroke_rear_leg.yaml", 20),
    # free period, four coupled legs: the case that changed from run to run
    "stroke_hover": lambda: stroke_numbers("stroke_four_legs_hover.yaml", 4),
    "leg_postures": leg_posture_numbers,
    "stance": stance_numbers,
}
# Solved with the virtual machine in the tests: its compiled library takes over a minute of gcc on a cold cache
# (the defect was in the NLP's assembly, not in the compiled code, and shows the same way in the VM).
VM_ONLY = {"stroke_hover"}


# ---- comparison --------------------------------------------------------------------------------------------
def as_hex(numbers: dict) -> dict:
    return {k: [float(v).hex() for v in np.ravel(np.asarray(x, float))] for k, x in numbers.items()}


def assert_bit_identical(a: dict, b: dict, what: str) -> None:
    ha, hb = as_hex(a), as_hex(b)
    assert ha.keys() == hb.keys()
    for k in ha:
        if ha[k] != hb[k]:
            x, y = (np.ravel(np.asarray(v[k], float)) for v in (a, b))
            diff = np.max(np.abs(x - y)) if x.shape == y.shape else f"shapes {x.shape} vs {y.shape}"
            pytest.fail(f"{what}: {k} differs (max |difference| {diff})")


def in_vm(kind: str) -> dict:
    """``KINDS[kind]`` in a fresh interpreter with CasADi's virtual machine only; numbers back as floats."""
    env = {**os.environ, "CRABSTER_PLAN_NO_COMPILE": "1"}
    proc = subprocess.run([sys.executable, __file__, kind], capture_output=True, text=True, env=env, cwd=ROOT)
    assert proc.returncode == 0, proc.stderr[-2000:]
    data = json.loads(proc.stdout.strip().splitlines()[-1])
    return {k: np.array([float.fromhex(v) for v in vals]) for k, vals in data.items()}


# ---- the tests ---------------------------------------------------------------------------------------------
@pytest.mark.parametrize("kind", list(KINDS))
def test_two_solves_in_one_process_are_bit_identical(kind, monkeypatch):
    if kind in VM_ONLY:
        monkeypatch.setenv("CRABSTER_PLAN_NO_COMPILE", "1")
    solve = KINDS[kind]()
    first = solve()
    second = solve()
    assert_bit_identical(first, second, f"{kind}, second solve")


@pytest.mark.parametrize("kind", ["plan", "stroke_rear_leg"])
def test_virtual_machine_gives_the_compiled_numbers(kind):
    """Compiled code (whatever optimisation flag the cache holds) and the virtual machine: the same bits."""
    compiled = {k: np.ravel(np.asarray(v, float)) for k, v in KINDS[kind]()().items()}
    assert_bit_identical(compiled, in_vm(kind), f"{kind}, virtual machine")


def test_ipopt_gradients_are_dense(monkeypatch):
    """IPOPT reads the objective gradient as a dense vector: a structural zero would be left unwritten."""

    monkeypatch.setenv("CRABSTER_PLAN_NO_COMPILE", "1")
    p = dataclasses.replace(load_stroke_problem(PROBLEMS / "stroke_four_legs_hover.yaml"), intervals=4)
    grad_f = StrokeTranscription(p).derivatives["grad_f"]
    assert grad_f.sparsity_out(1).is_dense()


if __name__ == "__main__":
    print(json.dumps(as_hex(KINDS[sys.argv[1]]()())))
