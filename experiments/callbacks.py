"""A Hydra callback that aggregates a sweep into its paper artifact when the sweep ends."""

from __future__ import annotations

import logging
from pathlib import Path
from typing import Any

from hydra.experimental.callback import Callback
from omegaconf import DictConfig

log = logging.getLogger(__name__)


class AggregateArtifact(Callback):
    """On ``on_multirun_end``, turn the sweep directory's results into ``artifact``.

    Runs in the launching process whatever the launcher (joblib, Ray, submitit), after every
    job has finished, and reads only the saved ``results.csv`` files.
    """

    def __init__(self, artifact: str, out_dir: str | None = None) -> None:
        self.artifact = artifact
        self.out_dir = out_dir

    def on_multirun_end(self, config: DictConfig, **kwargs: Any) -> None:
        from shiv.experiments.artifacts import aggregate

        sweep_dir = Path(config.hydra.sweep.dir)
        out = Path(self.out_dir) if self.out_dir else sweep_dir
        summary = aggregate(self.artifact, sweep_dir, out)
        log.info("%s written to %s\n%s", self.artifact, out, summary.to_string(index=False))
