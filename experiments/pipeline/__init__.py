"""The pipeline layer: what a reproduction runs, where, and what it records.

- :mod:`~shiv.experiments.pipeline.plan`: the stages of a scope (sweeps, random controls,
  ablations), as ``shiv-run -m`` would run each;
- :mod:`~shiv.experiments.pipeline.jobs`: every run (and grid point) of them as one graph of
  jobs, each waiting only for what it reads;
- :mod:`~shiv.experiments.pipeline.job_configs`: a job's config composed in-process, its run
  directory and fingerprint;
- :mod:`~shiv.experiments.pipeline.run_queue`: the queue that settles the graph (finished
  runs taken as they are, identical runs computed once);
- :mod:`~shiv.experiments.pipeline.executors`, :mod:`~shiv.experiments.pipeline.worker`: a
  local pool of worker processes or Ray tasks, many jobs a process;
- :mod:`~shiv.experiments.pipeline.driver`: the reproduction from plan to report, resumably;
- :mod:`~shiv.experiments.pipeline.records`, :mod:`~shiv.experiments.pipeline.timing`,
  :mod:`~shiv.experiments.pipeline.progress`: what each invocation did, the time table, the
  progress bar;
- :mod:`~shiv.experiments.pipeline.cli` (``shiv-aggregate``),
  :mod:`~shiv.experiments.pipeline.callbacks` and the other sweep-end callbacks (Hydra's
  end-of-sweep aggregation of a plain ``shiv-run -m``).
"""
