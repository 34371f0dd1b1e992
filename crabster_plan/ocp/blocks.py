"""Readers of the YAML blocks that every optimisation problem kind shares (one reader per block)."""

from __future__ import annotations

from crabster_plan.io.schema import Node
from crabster_plan.model.hydrodynamics import QUADRATURES, Quadrature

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
