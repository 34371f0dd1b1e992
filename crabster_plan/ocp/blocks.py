"""Readers of the YAML blocks that every optimisation problem kind shares (one reader per block)."""

from __future__ import annotations

from crabster_plan.io.schema import Node
from crabster_plan.model.hydrodynamics import QUADRATURES, Quadrature
from crabster_plan.ocp.nlp import Horizon

# The NLP's strip quadrature: with the speed smoothed (eps > 0) the integrand is smooth and 3 Gauss points per
# segment keep the Hessian small; every solution is then verified with the exact model (RECOMMENDED, eps = 0).
NLP_QUADRATURE = Quadrature("gauss", 3)


def parse_solver(node: Node) -> tuple[float, Quadrature, dict]:
    """The ``solver`` block of an optimisation problem file: speed smoothing ``eps`` [m/s] (default 0.01), the
    NLP's strip quadrature (default :data:`NLP_QUADRATURE`) and IPOPT options passed through."""
    sv = node.child("solver", None)
    eps, quad, ipopt = 0.01, NLP_QUADRATURE, {}
    if sv is not None:
        eps = sv.number("smoothing_eps_m_s", eps, positive=True)
        qn = sv.child("quadrature", None)
        if qn is not None:
            quad = Quadrature(qn.string("method", NLP_QUADRATURE.method, choices=QUADRATURES),
                              qn.integer("n", NLP_QUADRATURE.n, min=1))
            qn.finish()
        ip = sv.raw("ipopt", {})
        if not isinstance(ip, dict) or not all(isinstance(v, str | int | float) and not isinstance(v, bool)
                                               for v in ip.values()):
            raise sv.error("expected a mapping of IPOPT option names to numbers or strings", "ipopt")
        ipopt = dict(ip)
        sv.finish()
    return eps, quad, ipopt


def parse_horizon(node: Node, name: str) -> Horizon:
    """The horizon of a problem (``name``: ``duration`` for plans, ``period`` for strokes), in one spelling for
    every kind: ``<name>_s: T`` fixed, or ``<name>: {min_s, max_s}`` free [s], as keys of ``node`` (a plan's
    ``task``, a stroke's top level). ``<name>: {<name>_s: T}`` (the stroke files' fixed spelling) is read too."""
    fixed_key = f"{name}_s"
    if node.has(fixed_key) == node.has(name):
        raise node.error(f"expected exactly one of {fixed_key} (fixed) or {name}: {{min_s, max_s}} (free)")
    if node.has(fixed_key):
        return Horizon(node.number(fixed_key, positive=True), None, name)
    b = node.child(name)
    if b.has(fixed_key) == (b.has("min_s") or b.has("max_s")):
        raise b.error(f"expected either {fixed_key} (fixed) or min_s and max_s (free)")
    if b.has(fixed_key):
        h = Horizon(b.number(fixed_key, positive=True), None, name)
    else:
        lo, hi = b.number("min_s", positive=True), b.number("max_s", positive=True)
        if lo >= hi:
            raise b.error(f"expected min_s < max_s, got {lo:g} >= {hi:g}", "max_s")
        h = Horizon(None, (lo, hi), name)
    b.finish()
    return h
