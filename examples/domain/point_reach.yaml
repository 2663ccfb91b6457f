# @package _global_
# A domain of your own on the command line: this file plus the environment's module.
#
#   shiv-run --config-dir examples domain=point_reach scale=quick
#   shiv-run -m --config-dir examples sweep=budget domain=point_reach scale=quick
#
# Copy it as <your dir>/domain/<name>.yaml beside <your dir>/<module>.py (the config directory
# is put on the import path; an installed package works too) and change what is marked.
defaults:
  - /schema/domain/domain@domain
  # Your environment's constructor as the schema of domain.env (registered by shiv-run for
  # every domain/<name>.yaml of a --config-dir): a mistyped domain.env key fails at once.
  - /schema/env/point_reach@domain.env    # <- /schema/env/<name>@domain.env
  # The policy: a regressor for continuous controls (kernel_ridge), a classifier for
  # discrete ones (linear_svm); the env says which with control_type.
  - override /policy: kernel_ridge
  - _self_

domain:
  name: point_reach                       # <- <name>, as the file
  env:
    _target_: point_reach.PointReachEnv   # <- <module>.<YourEnv> (a shiv.ShivEnv)
    # Only the constructor parameters whose defaults you change, e.g.:
    start_noise: 0.3
    # trial_seed (what a seed varies: your env's trial) is passed by the run if the
    # constructor takes it; without it every seed runs the same trial.
  iterations: 10                          # online iterations at scale=paper
  horizon: 40                             # steps per roll-out
  demo_episodes: 2                        # D0: demonstrations of demo_horizon steps
  demo_horizon: 40
  sigma: 3.0                              # SHIV's bandwidths on standardised features
  sigma_r: 1.0                            # (choose them on your task: method.sigma=auto)
  eps: median                             # Eq. 4's allowable loss: median training L2 error
  eval_episodes: 3                        # evaluation episodes scoring each policy
  quick:                                  # scale=quick: a smoke run of seconds
    iterations: 3
    horizon: 30
    demo_episodes: 2
    demo_horizon: 30
