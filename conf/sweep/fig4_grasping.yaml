# @package _global_
# Fig. 4: grasping in clutter, 8 trials x {DAgger, SHIV}, until the cost is 0 (paper Sec. VI-A.2).
#   shiv-run -m sweep=fig4_grasping hydra/launcher=joblib
defaults:
  - override /domain: grasping

progress: false

hydra:
  sweep:
    dir: outputs/sweeps/fig4_grasping/${now:%Y-%m-%d_%H-%M-%S}
    subdir: ${method.name}/seed${seed}
  sweeper:
    params:
      method: dagger,shiv
      seed: range(0,8)
  callbacks:
    aggregate:
      _target_: shiv.experiments.callbacks.AggregateArtifact
      artifact: fig4_grasping
