# @package _global_
# Fig. 6: five query selectors fitted on D0 with the D0 policy, scored on its first roll-out,
# 50 tracks (paper Sec. VI-B.1).   shiv-run -m sweep=fig6_query_selection
defaults:
  - override /domain: driving

experiment: query_selection
progress: false

hydra:
  sweep:
    dir: outputs/sweeps/${hydra.runtime.choices.sweep}/${now:%Y-%m-%d_%H-%M-%S}
    subdir: seed${seed}
  sweeper:
    params:
      seed: range(1000,1050)
  callbacks:
    aggregate:
      _target_: shiv.experiments.callbacks.AggregateArtifact
      artifact: ${hydra.runtime.choices.sweep}
