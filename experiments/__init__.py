"""The paper-reproduction layer, installed as ``shiv.experiments``: the paper's reference
numbers, and the aggregation that turns saved runs into each figure and table.

Four layers, lowest first; a module imports only its own layer and lower ones
(``tests/test_structure.py``):

- the core, at the top of this folder: :mod:`~shiv.experiments.registry` (the paper's
  artifacts and their sweeps), :mod:`~shiv.experiments.measures` (normalisation, curves,
  the bootstrap), :mod:`~shiv.experiments.io` (finished runs only),
  :mod:`~shiv.experiments.numbers` (how a number of each unit is written);
- :mod:`shiv.experiments.artifacts`: one module per kind of figure or table, and the one
  table of how each selector is named and drawn;
- :mod:`shiv.experiments.report`: ``summary.csv``, the ablation table, ``REPORT.md``;
- :mod:`shiv.experiments.pipeline`: planning, launching and timing a reproduction.

The commands a user types sit above them: ``python -m shiv.experiments.reproduce``,
``python -m shiv.experiments.timing <out>`` and ``python -m shiv.experiments.compare A B``.
"""
