"""The report layer: ``summary.csv``, ``ablations.csv`` and ``REPORT.md`` with its Findings,
written from the artifacts' files and the runs' saved results.

- :mod:`~shiv.experiments.report.summary`: one row per headline quantity, ours beside the
  paper's, from each artifact kind;
- :mod:`~shiv.experiments.report.ablations`: the ablation registry and its table, each reading
  against its own matched random control;
- :mod:`~shiv.experiments.report.families`: the families of comparisons with random and their
  simultaneous (family-wise) intervals, from the artifacts' per-seed files;
- :mod:`~shiv.experiments.report.claims`: the claims the Findings make (``claims.csv``), what
  to run on fresh seeds to check them, and whether each held;
- :mod:`~shiv.experiments.report.findings`: the Findings that open the report;
- :mod:`~shiv.experiments.report.wording`: the quantity table and each row's verdict;
- :mod:`~shiv.experiments.report.document`: ``REPORT.md`` itself.
"""
