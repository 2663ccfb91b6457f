# @package _global_
# Table I: SHIV's bandwidth sigma in {1, 5, 10, 25, 50, 150, 200, 250, 350} x 40 tracks, 6
# iterations; the paper's six values and 5, 10, 25, where sigma still changes the flags on our
# standardised distances (paper Sec. VI-B.2).
#   shiv-run -m sweep=table1_sigma_sensitivity hydra/launcher=joblib
defaults:
  - common/artifact
  - override /domain: driving
  - override /method: shiv

# What Table I reads (studies/evaluation_cuts.py, rule 1): iteration 0's evaluation (C_base)
# and the last one's (the final performance), C_sup, iteration 0's flags and the last
# iteration's labels; no audit. The other iterations' eval_* columns are NaN.
eval_iterations: ends
audit: false

hydra:
  sweep:
    subdir: sigma${method.sigma}/seed${seed}
  sweeper:
    params:
      method.sigma: 1,5,10,25,50,150,200,250,350
      seed: range(0,40)
