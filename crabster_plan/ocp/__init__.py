"""Optimal-control machinery shared by every problem kind. Imports io and model.

- :mod:`.collocation` the schemes (points, quadrature weights, defect matrices);
- :mod:`.nlp` the NLP core: a per-point stage with compiled derivatives, point-major variables, labelled rows,
  block-diagonal assembly, IPOPT solve-or-raise with the binding constraints (what a problem kind provides is in
  its docstring);
- :mod:`.objectives` objective terms by name, one registry for plans and strokes;
- :mod:`.ipopt` the one IPOPT option set and the progress line;
- :mod:`.blocks` the YAML blocks every optimisation problem shares (solver, horizon).
"""
