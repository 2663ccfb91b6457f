# @package _global_
# Surgical needle insertion in SE(3) (paper Sec. VI-A.3, Fig. 5).
defaults:
  - /schema/domain/domain@domain
  - override /policy: kernel_ridge
  - _self_

domain:
  name: needle
  env:
    _target_: shiv.domains.needle.NeedleEnv
  iterations: 20
  horizon: 80
  demo_episodes: 3
  demo_horizon: 80
  sigma: 2.0
  sigma_r: 1.0
  eps: null
  quick:
    iterations: 3
    horizon: 40
    demo_episodes: 2
    demo_horizon: 40
