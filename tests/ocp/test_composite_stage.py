"""The composite per-point stage (ocp.nlp.CompositeStage) against the same stage written as one function: values,
the objective's gradient, the constraints' and integrands' Jacobians and the Lagrangian's Hessian, with CasADi's
own derivatives of the single function as the reference; and the checks on a part's variables."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from crabster_plan.ocp.nlp import CompositeStage, Part, PointStage


def _part(name: str, nw: int, npar: int, seed: int) -> ca.Function:
    """A small nonlinear stage (y, l, c) of nw variables and npar parameters."""
    w, p = ca.SX.sym("w", nw), ca.SX.sym("p", npar)
    rng = np.random.default_rng(seed)
    A = ca.DM(rng.normal(size=(3, nw)))
    y = ca.vertcat(ca.sin(ca.mtimes(A, w)) * p[0], w[0] * w[-1] + p[1] * ca.exp(0.1 * w[1]))
    l = ca.sumsqr(w) * p[0] + ca.cos(w[0] * p[1])
    c = ca.vertcat(w[0] ** 3, ca.dot(w, w) * p[1])
    return ca.Function(name, [w, p], [y, l, c], ["w", "par"], ["y", "l", "c"])


def test_a_composite_stage_has_the_derivatives_of_the_whole():
    nw = 7
    idx_a, idx_b, idx_c = (0, 1, 2, 5), (0, 3, 4, 6), (1, 2, 5, 6)
    fa, fb = _part("test_part_a", 4, 2, 1), _part("test_part_b", 4, 2, 2)
    sa, sb = PointStage(fa, "test part a"), PointStage(fb, "test part b")
    pars = [(1.3, -0.4), (0.7, 0.9), (-0.5, 1.1)]
    # two parts share one stage (as two legs of one leg file) with their own parameters
    comp = CompositeStage(nw, [Part(sa, idx_a, pars[0]), Part(sb, idx_b, pars[1]), Part(sa, idx_c, pars[2])])
    w = ca.SX.sym("w", nw)
    outs = [f(w[list(i)], ca.DM(pp)) for f, i, pp in ((fa, idx_a, pars[0]), (fb, idx_b, pars[1]),
                                                       (fa, idx_c, pars[2]))]
    y = ca.vertcat(*[o[0] for o in outs])
    l = sum(o[1] for o in outs)
    c = ca.vertcat(*[o[2] for o in outs])
    mu, cl, nu = ca.SX.sym("mu", y.shape[0]), ca.SX.sym("cl"), ca.SX.sym("nu", c.shape[0])
    H, _ = ca.hessian(ca.dot(mu, y) + cl * l + ca.dot(nu, c), w)
    ref = ca.Function("ref", [w, mu, cl, nu], [y, l, c, ca.gradient(l, w), ca.jacobian(y, w), ca.jacobian(c, w),
                                               ca.triu(H)])
    rng = np.random.default_rng(0)
    par = comp.par
    assert comp.ny == y.shape[0] and comp.nc == c.shape[0]
    for _ in range(3):
        wv, mv, nv = rng.normal(size=nw), rng.normal(size=comp.ny), rng.normal(size=comp.nc)
        cv = 0.7
        r = [np.asarray(ca.densify(v)) for v in ref(wv, mv, cv, nv)]
        got = [*comp.compiled(wv, par), comp.grad(wv, par), comp.jac_y(wv, par), comp.jac_c(wv, par),
               comp.hess(wv, par, mv, cv, nv)]
        for a, b in zip(got, r, strict=True):
            np.testing.assert_allclose(np.asarray(ca.densify(a)), b, rtol=1e-12, atol=1e-12)
        sym = comp.fn(wv, par)
        for a, b in zip(sym, r[:3], strict=True):
            np.testing.assert_allclose(np.asarray(a), b, rtol=1e-12, atol=1e-12)


def _body(name: str) -> ca.Function:
    """A part with only a shared row (a body's equation of motion to which the legs add their forces)."""
    w, p = ca.SX.sym("w", 2), ca.SX.sym("p", 1)
    return ca.Function(name, [w, p], [p[0] * w[1] - ca.sin(w[0]) * w[0], ca.SX(1, 1), w[0] ** 2],
                       ["w", "par"], ["y", "l", "c"])


def test_shared_rows_are_the_sum_of_the_parts_contributions():
    """With ``shared=1`` the last row of each part's y is summed over the parts (a leg's -F_x, the body's
    m dU/dt - F_body), the body part having no row of its own: values, Jacobians and Hessian (the parts take the
    shared row's multiplier with their own) against CasADi's derivatives of the whole written as one function."""
    nw = 8
    idx_a, idx_b, idx_body = (0, 1, 2, 6), (3, 4, 5, 6), (6, 7)
    fa, fbody = _part("test_part_shared", 4, 2, 3), _body("test_body_shared")
    sa, sbody = PointStage(fa, "test part with a shared row"), PointStage(fbody, "test body part")
    pars = [(1.3, -0.4), (0.7, 0.9), (2.5,)]
    comp = CompositeStage(nw, [Part(sa, idx_a, pars[0]), Part(sa, idx_b, pars[1]), Part(sbody, idx_body, pars[2])],
                          shared=1)
    w = ca.SX.sym("w", nw)
    oa, ob = fa(w[list(idx_a)], ca.DM(pars[0])), fa(w[list(idx_b)], ca.DM(pars[1]))
    obody = fbody(w[list(idx_body)], ca.DM(pars[2]))
    y = ca.vertcat(oa[0][:-1], ob[0][:-1], oa[0][-1] + ob[0][-1] + obody[0])
    l = oa[1] + ob[1] + obody[1]
    c = ca.vertcat(oa[2], ob[2], obody[2])
    mu, cl, nu = ca.SX.sym("mu", y.shape[0]), ca.SX.sym("cl"), ca.SX.sym("nu", c.shape[0])
    H, _ = ca.hessian(ca.dot(mu, y) + cl * l + ca.dot(nu, c), w)
    ref = ca.Function("ref", [w, mu, cl, nu], [y, l, c, ca.gradient(l, w), ca.jacobian(y, w), ca.jacobian(c, w),
                                               ca.triu(H)])
    assert comp.ny == 3 + 3 + 1 == y.shape[0] and comp.nc == 2 + 2 + 1
    rng = np.random.default_rng(1)
    for _ in range(3):
        wv, mv, nv = rng.normal(size=nw), rng.normal(size=comp.ny), rng.normal(size=comp.nc)
        r = [np.asarray(ca.densify(v)) for v in ref(wv, mv, 0.3, nv)]
        got = [*comp.compiled(wv, comp.par), comp.grad(wv, comp.par), comp.jac_y(wv, comp.par),
               comp.jac_c(wv, comp.par), comp.hess(wv, comp.par, mv, 0.3, nv)]
        for a, b in zip(got, r, strict=True):
            np.testing.assert_allclose(np.asarray(ca.densify(a)), b, rtol=1e-12, atol=1e-12)
    with pytest.raises(ValueError, match="shared rows"):
        CompositeStage(nw, [Part(sbody, idx_body, pars[2])], shared=2)


def test_a_part_takes_increasing_variables_of_the_point():
    fa = _part("test_part_a", 4, 2, 1)
    sa = PointStage(fa, "test part a")
    for idx in ((0, 2, 1, 3), (0, 1, 2, 9), (0, 1, 2)):
        with pytest.raises(ValueError, match="w_index"):
            CompositeStage(5, [Part(sa, idx, (1.0, 1.0))])
