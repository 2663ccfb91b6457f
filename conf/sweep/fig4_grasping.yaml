# @package _global_
# Fig. 4: grasping in clutter, 8 trials x {DAgger, SHIV}, until the cost is 0 (paper Sec. VI-A.2).
#   shiv-run -m sweep=fig4_grasping hydra/launcher=joblib
# SHIV's random control, matched per iteration to this sweep's SHIV runs on the
# same seeds; run it after the sweep, into the same directory (python -m
# shiv.experiments.reproduce does this for you):
#   shiv-run -m sweep=fig4_grasping method=random hydra.sweeper.params.method=random \
#     hydra.sweep.dir=DIR method.match_dir=DIR/shiv
defaults:
  - override /domain: grasping

progress: false

hydra:
  sweep:
    dir: outputs/sweeps/${hydra.runtime.choices.sweep}/${now:%Y-%m-%d_%H-%M-%S}
    subdir: ${method.name}/seed${seed}
  sweeper:
    params:
      method: dagger,shiv
      seed: range(0,8)
  callbacks:
    aggregate:
      _target_: shiv.experiments.callbacks.AggregateArtifact
      artifact: ${hydra.runtime.choices.sweep}
