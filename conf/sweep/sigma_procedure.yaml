# @package _global_
# The paper's bandwidth procedure beside the paper's bandwidths, per domain (paper Sec. VI: sigma
# and sigma_r tuned "by performing a grid search over different values on the surrogate loss
# for a single trial of SHIV for 3 iterations"). method.sigma=auto and method.sigma_r=auto
# search the product of the domain's two grids (shiv.app.tune.default_grid; fewer values at
# scale=quick) on the development trial given by the seed (5000: tune.seed follows it, never an
# evaluation seed). The run that follows learns with the chosen pair on that same trial for as
# many iterations as one grid trial (tune.iterations), with one evaluation episode of
# iteration 0's and the last policy only (eval_iterations: ends) and no audit: the search is
# the measurement, the run its record (sigma_chosen and sigma_r_chosen in results.csv, the grid
# table as sigma_grid.csv beside it), and the artifact reads nothing else
# (studies/evaluation_cuts.py, rule 1). The paper's values stay the defaults of every other
# sweep.
#   shiv-run -m sweep=sigma_procedure hydra/launcher=joblib
defaults:
  - common/artifact
  - override /method: shiv

method:
  sigma: auto
  sigma_r: auto
tune:
  seed: ${seed}
iterations: ${tune.iterations}
eval_episodes: 1
eval_iterations: ends
audit: false
pictures: false

hydra:
  sweep:
    subdir: ${domain.name}/seed${seed}
  sweeper:
    params:
      domain: driving,grasping,needle
      seed: "5000"
