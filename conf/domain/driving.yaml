# @package _global_
# Driving simulator on HOG features (paper Sec. VI-A.1, Fig. 3, Fig. 6, Table I).
defaults:
  - /schema/domain/domain@domain
  - override /policy: linear_svm
  - _self_

domain:
  name: driving
  env:
    _target_: shiv.domains.driving.DrivingEnv
  iterations: 6
  horizon: 700
  demo_episodes: 1
  demo_horizon: 1200
  sigma: 200.0
  sigma_r: 200.0
  eps: null
  quick:
    iterations: 2
    horizon: 60
    demo_episodes: 1
    demo_horizon: 120
