"""Objective terms by name: one registry for every problem kind.

A term is an integrand of the per-point quantities a stage computes (MODEL.md §7): a plan integrates it over
its duration (``int l dt``), a stroke averages it over its period (``<l>``). A stage names the terms it offers
(their weights are entries of its parameter vector, in that order), builds the quantities they read and gets
its weighted integrand from :func:`integrand`; a problem picks terms and weights by name. ``time`` has no
integrand: a client adds ``w T`` to its objective.

=====================  ===========================  ==========================================  ==============
name                   integrand                    reads                                        integral / mean
=====================  ===========================  ==========================================  ==============
``drag_energy``        ``qd . D``                   ``qd`` [rad/s], ``D`` [N m] water torque     J / W
``effort``             ``|tau|^2``                  ``tau`` [N m]                                N^2 m^2 s
``electrical_energy``  ``P_el``                     ``P_el`` [W] (:mod:`~crabster_plan.model.    J / W
                                                    actuators`)
``acceleration``       ``|qdd / a_s|^2``            ``acc`` (scaled, the regularization)         s / -
``electrical_power``   ``P_el / P_REF``             ``P_el`` [W]                                 - (scaled)
``thrust``             ``-d . F / F_REF``           ``direction`` (3), ``F`` (3) [N, body]       - (scaled)
``time``               (none: ``w T``)              --                                           s
=====================  ===========================  ==========================================  ==============

``thrust`` is negated so that minimising it maximises the mean force along ``d``; the scaled terms keep a
stroke's objective of order one (``F_REF`` [N], ``P_REF`` [W]).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

import casadi as ca

F_REF = 100.0  # [N] scale of force rows and of the thrust term
P_REF = 100.0  # [W] scale of power rows and of the electrical power term


@dataclass(frozen=True)
class Term:
    """One objective term: ``value(quantities)`` the raw integrand, weighted as ``sign w value / scale``."""

    name: str
    value: Callable[[Mapping], object] | None  # None: not an integrand (time)
    reads: tuple[str, ...]
    unit: str  # of the integral over time
    sign: float = 1.0
    scale: float = 1.0

    def weighted(self, w, quantities: Mapping):
        v = self.value(quantities)
        out = (-w if self.sign < 0 else w) * v
        return out / self.scale if self.scale != 1.0 else out


TERMS: dict[str, Term] = {t.name: t for t in (
    Term("drag_energy", lambda q: ca.dot(q["qd"], q["D"]), ("qd", "D"), "J"),
    Term("effort", lambda q: ca.sumsqr(q["tau"]), ("tau",), "N^2 m^2 s"),
    Term("electrical_energy", lambda q: q["P_el"], ("P_el",), "J"),
    Term("acceleration", lambda q: q["acc"], ("acc",), "s"),
    Term("electrical_power", lambda q: q["P_el"], ("P_el",), "-", scale=P_REF),
    Term("thrust", lambda q: ca.dot(q["direction"], q["F"]), ("direction", "F"), "-", sign=-1.0, scale=F_REF),
    Term("time", None, (), "s"),
)}


def term(name: str) -> Term:
    """The registered term ``name``; ValueError naming the known ones otherwise."""
    try:
        return TERMS[name]
    except KeyError:
        raise ValueError(f"unknown objective term {name!r}; expected one of {', '.join(TERMS)}") from None


def integrand(names: Sequence[str], quantities: Mapping, weights):
    """``sum_k sign_k weights[k] value_k(quantities) / scale_k`` over the terms ``names`` (integrands only),
    ``weights`` indexable in the same order (a CasADi vector of parameters)."""
    out = None
    for k, name in enumerate(names):
        t = term(name)
        if t.value is None:
            raise ValueError(f"objective term {name!r} is not an integrand")
        missing = [r for r in t.reads if r not in quantities]
        if missing:
            raise ValueError(f"objective term {name!r} needs {', '.join(missing)} from the stage")
        wt = t.weighted(weights[k], quantities)
        out = wt if out is None else out + wt
    return out if out is not None else 0


def values(names: Sequence[str], quantities: Mapping) -> list:
    """The raw integrands of the terms ``names``, for reports."""
    return [term(n).value(quantities) for n in names]


def weights(names: Sequence[str], given: Mapping[str, float]) -> list[float]:
    """The weights of ``names`` from ``given`` (0 for a term not given); an unknown name in ``given`` raises."""
    for n in given:
        term(n)
    return [float(given.get(n, 0.0)) for n in names]
