# @package _global_
# Fig. 3: driving on HOG features, 40 tracks x {DAgger, SHIV}, 6 iterations (paper Sec. VI-A.1).
#   shiv-run -m sweep=fig3_driving hydra/launcher=joblib
defaults:
  - override /domain: driving

progress: false

hydra:
  sweep:
    dir: outputs/sweeps/fig3_driving/${now:%Y-%m-%d_%H-%M-%S}
    subdir: ${method.name}/seed${seed}
  sweeper:
    params:
      method: dagger,shiv
      seed: range(0,40)
  callbacks:
    aggregate:
      _target_: shiv.experiments.callbacks.AggregateArtifact
      artifact: fig3_driving
