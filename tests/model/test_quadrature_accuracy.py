"""The recommended quadrature meets its stated accuracy on every part and state (MODEL.md §5).

``RECOMMENDED`` (``exact``, n = 10) against an independent, converged integration: the vectorized numpy strips of
:func:`crabster_plan.model.reference.fluid_torque_converged` (own DH chain, ``atan2`` angle of attack, torques
from each strip's moment about the joint axes; midpoint strips with Richardson extrapolation, ~2e-7 or better
at 160 strips; the hardest states are judged again against 480 strips, ~1e-8). Seeded random states within the
joint and speed limits of each shipped leg, 1,000 in still water and 1,000 in a random current of up to
0.2 m/s per axis: the worst relative error of ``tau_drag``, ``tau_lift`` and ``tau_fluid`` (2-norm over the
joints, per state) must stay below 1e-6. Before the graded rule of ``_graded_split`` the rear leg failed it at
1-4 % of its states (worst 2.5e-4 on the lift), where a flat or elliptic segment's normal speed nearly
vanishes part-way along it.
"""

from __future__ import annotations

import numpy as np
import pytest

from crabster_plan.model.reference import fluid_torque_converged

LEGS = (("scara_paper.yaml", None), ("cr6000_rear_leg.yaml", None), ("cr6000_forward_leg.yaml", None))
STATES = 1000
STRIPS = 160
TARGET = 1e-6
PARTS = ("tau_drag", "tau_lift", "tau_fluid")


def random_states(leg, count, rng):
    """``q, qd`` within the joint and velocity limits (as ``crabster-plan bench torque`` samples them)."""
    lo = np.array([j.limits.lower if j.limits.lower is not None else -np.pi for j in leg.joints])
    hi = np.array([j.limits.upper if j.limits.upper is not None else np.pi for j in leg.joints])
    vmax = np.array([j.limits.velocity if j.limits.velocity is not None else 1.0 for j in leg.joints])
    q = lo[:, None] + (hi - lo)[:, None] * rng.random((leg.dof, count))
    qd = vmax[:, None] * (2 * rng.random((leg.dof, count)) - 1)
    return q, qd


def relative_errors(out: dict, ref: dict, part: str) -> np.ndarray:
    scale = np.linalg.norm(ref[part], axis=0)
    return np.linalg.norm(out[part] - ref[part], axis=0) / scale


@pytest.mark.parametrize("current", [False, True], ids=["still", "current"])
@pytest.mark.parametrize("file,leg_name", LEGS, ids=[f.removesuffix(".yaml") for f, _ in LEGS])
def test_recommended_quadrature_within_1e_6(model_cache, file, leg_name, current):
    model = model_cache(file, leg_name)
    leg = model.leg
    rng = np.random.default_rng(20261216 + 7 * current + 31 * len(file))
    q, qd = random_states(leg, STATES, rng)
    flow = rng.uniform(-0.2, 0.2, (3, STATES)) if current else np.zeros((3, STATES))
    ref = fluid_torque_converged(leg, model.rho, q, qd, flow, strips=STRIPS)
    raw = model.batched("fluid_torque")(q, qd, flow, 0.0)
    out = dict(zip(("tau_drag", "tau_lift", "tau_fluid"), raw[:3], strict=True))
    errors = {}
    for part in PARTS:
        if not np.any(np.abs(ref[part]) > 1e-12):  # no lift on circular sections
            assert np.max(np.abs(out[part])) < 1e-12
            continue
        errors[part] = relative_errors(out, ref, part)
    # The reference at 160 strips is good to ~2e-7 (rarely ~1e-6 where a part is small): judge the five hardest
    # states of each part, and every state off by more than a tenth of the target, again against a reference
    # three times finer (~1e-8), so that the comparison measures the model, not the reference.
    hard = sorted({int(k) for e in errors.values() for k in np.argsort(e)[-5:]}
                  | {int(k) for e in errors.values() for k in np.flatnonzero(e > 0.1 * TARGET)})
    fine = fluid_torque_converged(leg, model.rho, q[:, hard], qd[:, hard], flow[:, hard], strips=3 * STRIPS)
    sub = {p: out[p][:, hard] for p in PARTS}
    worst = {}
    for part, err in errors.items():
        err[hard] = relative_errors(sub, fine, part)
        worst[part] = float(err.max())
    assert all(e < TARGET for e in worst.values()), worst


def test_graded_rule_fixes_the_issue_state(model_cache):
    """The state of issue 13: hip-yaw drag -0.2173125 with gauss_split, converged -0.2173182."""
    model = model_cache("cr6000_rear_leg.yaml")
    q = np.array([0.477889, -1.529174, -1.913638, -1.707048])
    qd = np.array([0.084336, 0.337425, 0.718015, -0.135884])
    flow = np.array([0.134727, 0.02838, 0.180282])
    out = model.evaluate_fluid(q, qd, flow)
    ref = fluid_torque_converged(model.leg, model.rho, q, qd, flow, strips=480)
    # the issue's figure is the strip drag alone: take off the paddle's axial damping (test_section_moments)
    z = np.asarray(model.frames(q)[1])
    we = z[:, 3] @ (z[:, :4] @ qd)
    axial = -1025.0 * 1.98 * 0.30**4 * 0.75 / 64 * we * abs(we) * (z[:, 0] @ z[:, 3])
    assert ref["tau_drag"][0, 0] - axial == pytest.approx(-0.2173182, abs=5e-8)
    for part in PARTS:
        np.testing.assert_allclose(out[part], ref[part][:, 0], rtol=0,
                                   atol=1e-7 * np.linalg.norm(ref[part][:, 0]))
