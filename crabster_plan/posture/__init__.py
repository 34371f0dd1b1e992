"""Posture studies: the paper's SCARA, a leg's drag-optimal postures, the whole robot's stance in a current.

Three problem kinds, each with one ``run`` (the only place that draws):

- ``kind: postures``: :mod:`~crabster_plan.posture.scara` (the paper's SCARA, Sec. 4, Figs. 6-8);
- ``kind: leg_postures``: :mod:`~crabster_plan.posture.leg` over :mod:`~crabster_plan.posture.search`
  (quantities, batched sweeps, multi-start IPOPT);
- ``kind: stance``: :mod:`~crabster_plan.posture.stance_problem` over :mod:`~crabster_plan.posture.stance`
  (loads, foot forces, margins) and :mod:`~crabster_plan.posture.stance_optimise` (the stance NLP).

What they share: :mod:`~crabster_plan.posture.sweep` (``Axis``, ``Sweep``, ``SweepResult``, ``VelocityCase`` and
their readers), :mod:`~crabster_plan.io.jobs` (the one job executor behind ``--workers``),
:mod:`~crabster_plan.posture.common` (robot and leg of a problem file, cached models, text helpers) and
:mod:`~crabster_plan.posture.plots` (every figure; imports matplotlib).
"""
