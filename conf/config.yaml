# shiv-run: one run of online learning from demonstration (DAgger or SHIV, paper Sec. V).
# Choose a piece per group from the command line, e.g.
#   shiv-run domain=driving method=shiv scale=quick seed=3
defaults:
  - run_schema
  - policy: kernel_ridge
  - domain: needle
  - method: shiv
  - scale: paper
  - _self_
  - sweep: none           # after _self_: a sweep's hydra.sweep.dir and settings win

seed: 0

hydra:
  run:
    dir: outputs/runs/${domain.name}/${method.name}/${now:%Y-%m-%d_%H-%M-%S}_seed${seed}
  sweep:
    dir: outputs/multirun/${now:%Y-%m-%d_%H-%M-%S}
    subdir: ${hydra.job.num}
  job:
    chdir: false
