# @package _global_
# Grasping in clutter with a 4-DOF arm in pymunk (paper Sec. VI-A.2, Fig. 4).
defaults:
  - /schema/domain/domain@domain
  - override /policy: kernel_ridge
  - _self_

domain:
  name: grasping
  env:
    _target_: shiv.domains.grasping.GraspingEnv
  iterations: 10
  horizon: 150
  demo_episodes: 1
  demo_horizon: 150
  sigma: 6.0
  sigma_r: 5.0
  eps: null
  stop_cost: 0.0
  quick:
    iterations: 2
    horizon: 40
    demo_episodes: 1
    demo_horizon: 40
