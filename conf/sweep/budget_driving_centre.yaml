# @package _global_
# Driving's equal-budget rows under a supervisor DAgger can match (the ablation
# driving_supervisor_centre's supervisor): SHIV, novelty and random at 15 and 40 % of each
# roll-out on the budget curves' 20 tracks. The default supervisor maximises arc length with no
# margin (its DAgger plateaus at 0.83-0.85); this one weighs the centre line 0.25 and looks 3
# steps ahead (DAgger 0.965 at iteration 6 on development tracks 5100-5139,
# studies/driving_supervisor_calibration.py).
#   shiv-run -m sweep=budget_driving_centre
defaults:
  - common/artifact
  - override /domain: driving

domain:
  env:
    search_centre_weight: 0.25
    search_depth: 3

hydra:
  sweep:
    subdir: ${method.name}/budget${method.budget}/seed${seed}
  sweeper:
    params:
      method: random,novelty,shiv
      method.budget: 0.15,0.4
      seed: range(0,20)
