# @package _global_
# What every paper sweep shares (each conf/sweep/<artifact>.yaml includes it first in its
# defaults list and sets only its domain, its swept parameters and, where its jobs are not
# named by method and seed, its job subdirectory): no progress bars, one directory per
# sweep and launch, and the callback that aggregates the artifact when the sweep ends.
progress: false

hydra:
  sweep:
    dir: outputs/sweeps/${hydra.runtime.choices.sweep}/${now:%Y-%m-%d_%H-%M-%S}
    subdir: ${method.name}/seed${seed}
  callbacks:
    aggregate:
      _target_: shiv.experiments.pipeline.callbacks.AggregateArtifact
      artifact: ${hydra.runtime.choices.sweep}
