"""The shared NLP core (crabster_plan.ocp.nlp) on a problem with a closed form, as a third client would use it.

A unit mass moved rest to rest over a unit distance in unit time with least effort ``int u^2 dt``: the optimum is
``q = 3 t^2 - 2 t^3``, peak speed 1.5 at t = 1/2, force ``u = 6 - 12 t`` (+-6 at the ends); a cubic, which the
Hermite-Simpson scheme represents exactly. With a force bound ``|u| <= 4`` the bound binds at both ends.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

from crabster_plan.io.errors import SolveError
from crabster_plan.ocp import objectives
from crabster_plan.ocp.collocation import make_scheme
from crabster_plan.ocp.nlp import BIG, CollocationNLP, Horizon, PointRows, PointStage, Rows, Variables, chain_defects
from crabster_plan.plan.problem import load_problem
from crabster_plan.plan.transcription import Transcription

PROBLEMS = Path(__file__).resolve().parents[2] / "problems"


def _mass_stage() -> ca.Function:
    """``w = [q, qd, qdd]`` (unscaled), ``par = [w_effort, u_ref]``: ``y = u / u_ref``, ``l = w u^2``."""
    w, par = ca.SX.sym("w", 3), ca.SX.sym("par", 2)
    u = w[2]  # unit mass: force = acceleration
    l = objectives.integrand(["effort"], {"tau": u}, [par[0]])
    return ca.Function("unit_mass_stage", [w, par], [u / par[1], l], ["w", "par"], ["y", "l"])


def _mass_nlp(u_max: float = np.inf, N: int = 8, free: bool = False):
    scheme = make_scheme("hermite_simpson")
    P = N * scheme.m + 1
    var = Variables(3, P, Horizon(None, (0.5, 2.0)) if free else Horizon(1.0))
    W, T = var.W, var.T
    one = ca.DM.ones(1)
    rows = Rows()
    rows.add("defect_q", chain_defects(W[0, :], W[1, :], one, scheme, N, T / N))
    rows.add("defect_qd", chain_defects(W[1, :], W[2, :], one, scheme, N, T / N))
    points = PointRows(1)
    if np.isfinite(u_max):
        points.add("force", [0], range(P), -1.0, 1.0)
    nlp = CollocationNLP(PointStage(_mass_stage()), var, [1.0, u_max if np.isfinite(u_max) else 1.0],
                         scheme.weights(N), rows, points, objective="integral", time_weight=1.0 if free else 0.0)
    lo, hi = np.full((3, P), -BIG), np.full((3, P), BIG)
    lo[0, 0] = hi[0, 0] = 0.0
    lo[0, -1] = hi[0, -1] = 1.0
    lo[1, [0, -1]] = hi[1, [0, -1]] = 0.0
    lbx, ubx = var.box(lo, hi)
    t = scheme.times(N, 1.0)
    x0 = np.clip(var.pack(np.vstack([t, np.ones(P), np.zeros(P)])), lbx, ubx)
    return nlp, var, scheme, x0, lbx, ubx


@pytest.mark.parametrize("derivatives", ["compiled", "automatic"])
def test_rest_to_rest_unit_mass_has_the_closed_form(derivatives):
    nlp, var, scheme, x0, lbx, ubx = _mass_nlp()
    solved = nlp.solve(x0, lbx, ubx, {}, "unit mass", progress=False, derivatives=derivatives)
    assert solved.success, solved.status
    W = var.unpack(solved.x)
    t = scheme.times(8, 1.0)
    np.testing.assert_allclose(W[0], 3 * t**2 - 2 * t**3, atol=1e-8)
    np.testing.assert_allclose(W[1], 6 * t - 6 * t**2, atol=1e-8)
    np.testing.assert_allclose(W[2], 6 - 12 * t, atol=1e-7)
    assert np.max(W[1]) == pytest.approx(1.5, abs=1e-8)
    f = ca.Function("f", [nlp.x], [nlp.f])
    assert float(f(solved.x)) == pytest.approx(12.0, rel=1e-8)  # int (6 - 12 t)^2 dt


def test_derivatives_match_finite_differences_with_a_free_horizon():
    nlp, var, _scheme, x0, _lbx, _ubx = _mass_nlp(u_max=8.0, free=True)
    rng = np.random.default_rng(3)
    x = x0 + 0.1 * rng.standard_normal(x0.size)
    x[-1] = 1.2
    lam_f, lam_g = 0.8, rng.standard_normal(nlp.lbg.size)
    gf, jg, hl = (nlp.derivatives[k] for k in ("grad_f", "jac_g", "hess_lag"))
    f = ca.Function("f", [nlp.x], [nlp.f])
    g = ca.Function("g", [nlp.x], [nlp.g])

    def lag_grad(xx):
        return lam_f * np.asarray(gf(xx, [])[1]).ravel() + np.asarray(jg(xx, [])[1].full()).T @ lam_g

    d, n = 1e-6, x.size
    E = np.eye(n) * d
    G_fd = np.array([(float(f(x + e)) - float(f(x - e))) / (2 * d) for e in E])
    J_fd = np.array([(np.asarray(g(x + e)).ravel() - np.asarray(g(x - e)).ravel()) / (2 * d) for e in E]).T
    H_fd = np.array([(lag_grad(x + e) - lag_grad(x - e)) / (2 * d) for e in E])
    np.testing.assert_allclose(np.asarray(gf(x, [])[1]).ravel(), G_fd, rtol=1e-6, atol=1e-6)
    np.testing.assert_allclose(np.asarray(jg(x, [])[1].full()), J_fd, rtol=1e-6, atol=1e-6)
    Hu = np.asarray(hl(x, [], lam_f, lam_g).full())
    assert np.allclose(np.tril(Hu, -1), 0.0)
    np.testing.assert_allclose(Hu + np.triu(Hu, 1).T, (H_fd + H_fd.T) / 2, rtol=1e-5, atol=1e-5)


def test_an_infeasible_bound_raises_with_the_binding_rows():
    nlp, _var, _scheme, x0, lbx, ubx = _mass_nlp(u_max=2.0)  # rest to rest in 1 s needs |u| >= 4
    solved = nlp.solve(x0, lbx, ubx, {"max_iter": 60}, "unit mass", progress=False)
    assert not solved.success
    with pytest.raises(SolveError) as ei:
        nlp.raise_on_failure(solved, "mass.yaml", None, nlp.binding)
    msg = str(ei.value)
    assert msg.startswith(f"mass.yaml: IPOPT returned {solved.status} after ")
    assert "binding or violated: " in msg and ("force (violated by up to" in msg or "defect" in msg), msg


def test_a_plan_solves_the_same_with_compiled_and_automatic_derivatives():
    """The plan transcription is a client of the core: CasADi's own derivatives of its symbolic stage give the
    same solution as the assembled compiled ones (the stroke's twin: tests/stroke/test_stroke.py)."""
    p = dataclasses.replace(load_problem(PROBLEMS / "rear_leg_swing.yaml"), intervals=6)
    tr = Transcription(p)
    a = tr.solve(progress=False)
    b = tr.solve(progress=False, derivatives="automatic")
    assert a.success and b.success
    assert b.objective == pytest.approx(a.objective, rel=1e-9)
    np.testing.assert_allclose(b.q, a.q, atol=1e-8)
    with pytest.raises(ValueError, match="compiled or automatic"):
        tr.solve(progress=False, derivatives="numeric")


def test_the_progress_line_writes_to_the_stderr_of_the_moment(monkeypatch):
    """The IPOPT progress callback writes to ``sys.stderr`` as it is when it writes, not the stream it was
    when the module was imported (a caller that replaced and closed it made every later solve fail)."""
    import io
    import sys

    from crabster_plan.ocp.ipopt import _Progress

    cb = _Progress(1, 0, "swing")
    buf = io.StringIO()
    monkeypatch.setattr(sys, "stderr", buf)
    for _ in range(25):
        assert cb.eval([0.0, 1.5]) == [0]
    assert buf.getvalue() == "swing: IPOPT iteration   25, objective 1.5\n"


def test_a_solve_runs_mumpss_blas_on_one_thread_with_the_same_optimum(monkeypatch):
    """After a solve, the OpenBLAS bundled with CasADi (MUMPS's) runs one thread (``ocp.ipopt.single_thread_blas``),
    and the optimum is still the closed form's."""
    import ctypes

    from crabster_plan.ocp import ipopt

    lib = Path(ca.__file__).resolve().parent / "libcasadi-tp-openblas.so.0"
    if not lib.exists():
        pytest.skip("this CasADi has no bundled OpenBLAS")
    monkeypatch.delenv("OPENBLAS_NUM_THREADS", raising=False)
    ipopt.single_thread_blas.cache_clear()
    blas = ctypes.CDLL(str(lib))
    blas.openblas_set_num_threads(2)
    nlp, var, scheme, x0, lbx, ubx = _mass_nlp()
    solved = nlp.solve(x0, lbx, ubx, {}, "unit mass", progress=False)
    assert blas.openblas_get_num_threads() == 1
    assert solved.success, solved.status
    t = scheme.times(8, 1.0)
    np.testing.assert_allclose(var.unpack(solved.x)[0], 3 * t**2 - 2 * t**3, atol=1e-8)


# ---- limits between the points: the NLP's rows are the exported interpolant ------------------------------------
@pytest.mark.parametrize("scheme_name", ["hermite_simpson", "radau", "trapezoidal"])
def test_step_samples_are_the_exported_interpolant(scheme_name):
    from crabster_plan.motion.trajectory import Trajectory
    from crabster_plan.ocp.nlp import midstep_rate, midstep_value, step_samples

    scheme, N, T = make_scheme(scheme_name), 5, 2.3
    t = scheme.times(N, T)
    rng = np.random.default_rng(7)
    Q, V, A = (rng.normal(size=(3, t.size)) for _ in range(3))
    tr = Trajectory(t, Q, V, A, ("a", "b", "c"))
    for th in (0.1, 0.25, 0.5, 0.8):
        val, rate = (np.asarray(ca.DM(v)) for v in step_samples(ca.DM(Q), ca.DM(V), ca.DM(A), scheme, N, T, th))
        q, qd, _ = tr.sample(t[:-1] + th * np.diff(t))
        assert np.allclose(val, q, rtol=0, atol=1e-12)
        assert np.allclose(rate, qd, rtol=0, atol=1e-11)
    # the closed forms of the middle, which the plans and strokes use
    val, rate = step_samples(ca.DM(Q), ca.DM(V), ca.DM(A), scheme, N, T, 0.5)
    assert np.allclose(np.asarray(val), np.asarray(midstep_value(ca.DM(Q), ca.DM(V), ca.DM(A), scheme, N, T)),
                       rtol=0, atol=1e-13)
    assert np.allclose(np.asarray(rate), np.asarray(midstep_rate(ca.DM(Q), ca.DM(V), ca.DM(A), scheme, N, T)),
                       rtol=0, atol=1e-12)


@pytest.mark.parametrize("scheme_name,spi", [("hermite_simpson", 8), ("hermite_simpson", 6), ("radau", 8),
                                             ("trapezoidal", 4)])
def test_the_verified_fractions_cover_every_sample_of_the_verification_grid(scheme_name, spi):
    from crabster_plan.ocp.nlp import verified_fractions

    scheme, N = make_scheme(scheme_name), 6
    fr = np.array(verified_fractions(scheme, N, spi))
    assert np.all((fr > 0) & (fr < 1))
    pts = scheme.times(N, 1.0)
    fine = np.linspace(0, 1, N * spi + 1)
    k = np.clip(np.searchsorted(pts, fine, side="right") - 1, 0, pts.size - 2)
    s = (fine - pts[k]) / (pts[k + 1] - pts[k])
    inside = s[(s > 1e-9) & (s < 1 - 1e-9)]
    assert inside.size > 0
    assert np.min(np.abs(inside[:, None] - fr[None, :]), axis=1).max() < 1e-8
    if scheme_name == "hermite_simpson" and spi == 8:
        assert tuple(fr) == (0.25, 0.5, 0.75)


def test_largest_admissible_brackets_a_threshold_and_reports_every_trial():
    """Bisection on a known threshold: the answer holds and lies within ``tol`` below it, the reason is the
    nearest failure's, and every trial (``hi`` first) is reported."""
    from crabster_plan.ocp.search import largest_admissible

    seen = []
    x, why = largest_admissible(lambda v: (v <= 0.37, f"fails at {v:.4f}"), 0.0, 1.0, 0.01,
                                lambda v, ok, w: seen.append((v, ok)))
    assert 0.36 <= x <= 0.37 and why.startswith("fails at 0.37")
    assert seen[0] == (1.0, False) and len(seen) == 1 + 7  # hi, then ceil(log2(1 / 0.01)) halvings
    assert all(ok == (v <= 0.37) for v, ok in seen)
    assert largest_admissible(lambda v: (True, ""), 0.0, 2.0, 0.1) == (2.0, "")
