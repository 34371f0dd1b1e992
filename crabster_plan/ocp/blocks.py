"""Readers of the YAML blocks that every optimisation problem kind shares (one reader per block)."""

from __future__ import annotations

from dataclasses import dataclass

from crabster_plan.io.schema import Node
from crabster_plan.model.constants import DEG
from crabster_plan.model.hydrodynamics import QUADRATURES, Quadrature
from crabster_plan.ocp.collocation import SCHEMES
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


def parse_transcription(node: Node, intervals: int, min_intervals: int, schemes: tuple[str, ...] = tuple(SCHEMES)
                        ) -> tuple[str, int | None, int]:
    """The ``transcription`` block: ``scheme`` (default hermite_simpson, among ``schemes``), ``degree`` (radau
    only, default 3) and ``intervals`` (default ``intervals``, at least ``min_intervals``)."""
    tr = node.child("transcription", None)
    scheme, degree = "hermite_simpson", None
    if tr is not None:
        scheme = tr.string("scheme", scheme, choices=schemes)
        if tr.has("degree") and scheme != "radau":
            raise tr.error(f"degree applies to the radau scheme only, not {scheme}", "degree")
        degree = tr.integer("degree", 3, min=1) if scheme == "radau" else None
        intervals = tr.integer("intervals", intervals, min=min_intervals)
        tr.finish()
    return scheme, degree, intervals


@dataclass(frozen=True)
class Verify:
    """The ``verify`` block: relative ``limit_tol``, ``samples_per_interval`` of the fine grid, and for plans the
    simulated drift ``state_drift_tol`` [rad] over restart windows of ``drift_horizon`` [s]."""

    limit_tol: float = 1e-3
    samples_per_interval: int = 8
    state_drift_tol: float = 0.5 * DEG
    drift_horizon: float = 0.1


def parse_verify(node: Node, drift: bool) -> Verify:
    """The ``verify`` block (:class:`Verify`); ``drift`` admits the drift keys (plans: ``state_drift_deg``,
    ``drift_horizon_s``)."""
    vf = node.child("verify", None)
    v = Verify()
    if vf is None:
        return v
    kw = {}
    if drift:
        kw["state_drift_tol"] = vf.number("state_drift_deg", 0.5, positive=True) * DEG
        kw["drift_horizon"] = vf.number("drift_horizon_s", 0.1, positive=True)
    kw["limit_tol"] = vf.number("limit_tolerance", v.limit_tol, min=0.0)
    kw["samples_per_interval"] = vf.integer("samples_per_interval", v.samples_per_interval, min=1)
    vf.finish()
    return Verify(**kw)


@dataclass(frozen=True)
class Seabed:
    """``constraints.seabed``: the plane ``z`` [m, body frame], every checked leg point ``clearance`` [m] above
    it; ``points`` which points (plans: all | foot); strokes may bound the normal speed ``max_normal_speed``
    [m/s] of the leg points within ``band`` [m] above the plane."""

    z: float
    clearance: float = 0.0
    points: str = "all"
    band: float | None = None
    max_normal_speed: float | None = None


def parse_seabed(constraints: Node | None, points: bool = False, near_bed: bool = False) -> Seabed | None:
    """The ``seabed`` block of a ``constraints`` node (None without one); ``points`` admits ``points: all|foot``,
    ``near_bed`` the ``near_bed_speed: {band_m, max_normal_speed_m_s}`` block."""
    sb = constraints.child("seabed", None) if constraints is not None else None
    if sb is None:
        return None
    z = sb.number("z_m")
    clearance = sb.number("clearance_m", 0.0, min=0.0)
    pts = sb.string("points", "all", choices=("all", "foot")) if points else "all"
    band = vmax = None
    if near_bed:
        ns = sb.child("near_bed_speed", None)
        if ns is not None:
            band = ns.number("band_m", positive=True)
            vmax = ns.number("max_normal_speed_m_s", positive=True)
            ns.finish()
    sb.finish()
    return Seabed(z, clearance, pts, band, vmax)
