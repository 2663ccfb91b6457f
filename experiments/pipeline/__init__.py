"""The pipeline layer: what a reproduction launches, how, and what it records.

- :mod:`~shiv.experiments.pipeline.plan`: the stages (sweeps, random controls, ablations);
- :mod:`~shiv.experiments.pipeline.launch`: one stage as a process group;
- :mod:`~shiv.experiments.pipeline.stages`: the stage log, written and read in one place;
- :mod:`~shiv.experiments.pipeline.driver`: the reproduction from plan to report, resumably;
- :mod:`~shiv.experiments.pipeline.progress`, :mod:`~shiv.experiments.pipeline.timing`,
  :mod:`~shiv.experiments.pipeline.finished_stages`: the progress bar, the time table, the
  stages found finished without a launch;
- :mod:`~shiv.experiments.pipeline.cli` (``shiv-aggregate``),
  :mod:`~shiv.experiments.pipeline.callbacks` (Hydra's end-of-sweep aggregation),
  :mod:`~shiv.experiments.pipeline.sweep_process` (a stage's ``shiv-run -m``).
"""
