"""Readers of the YAML blocks that every optimisation problem kind shares (one reader per block)."""

from __future__ import annotations

from crabster_plan.io.schema import MAX_QUADRATURE_POINTS, Node, check_ipopt_options
from crabster_plan.model.hydrodynamics import QUADRATURES, Quadrature

# The NLP's strip quadrature: with the speed smoothed (eps > 0) the integrand is smooth and 3 Gauss points per
# segment keep the Hessian small; every solution is then verified with the exact model (RECOMMENDED, eps = 0).
NLP_QUADRATURE = Quadrature("gauss", 3)


def parse_solver(node: Node) -> tuple[float, Quadrature, dict]:
    """The ``solver`` block of an optimisation problem file: speed smoothing ``eps`` [m/s] (default 0.01), the
    NLP's strip quadrature (default :data:`NLP_QUADRATURE`) and IPOPT options, checked against IPOPT's own list."""
    sv = node.child("solver", None)
    eps, quad, ipopt = 0.01, NLP_QUADRATURE, {}
    if sv is not None:
        eps = sv.number("smoothing_eps_m_s", eps, positive=True)
        qn = sv.child("quadrature", None)
        if qn is not None:
            quad = Quadrature(qn.string("method", NLP_QUADRATURE.method, choices=QUADRATURES),
                              qn.integer("n", NLP_QUADRATURE.n, min=1, max=MAX_QUADRATURE_POINTS,
                                         why="points per segment"))
            qn.finish()
        ipopt = check_ipopt_options(sv.raw("ipopt", {}), sv.file, sv.key_path("ipopt"))
        sv.finish()
    return eps, quad, ipopt
