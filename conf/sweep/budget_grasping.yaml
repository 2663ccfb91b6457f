# @package _global_
# Equal-budget learning curves (grasping): every selector asks the same share b of each roll-out
# (method.budget=b: its round(b x T) highest-scoring states at every online iteration), on
# Fig. 4's 8 trials. Random at the same budget is the reference: it asks a random share b.
# No confidence: it needs a classifier's decision boundary, and these controls are continuous.
# The question: does a selector's choice of states beat asking as many random ones?
#   shiv-run -m sweep=budget_grasping hydra/launcher=joblib
defaults:
  - common/artifact
  - override /domain: grasping

# What the curves read (studies/evaluation_cuts.py, rule 1): every iteration's evaluation; no
# audit.
audit: false

hydra:
  sweep:
    subdir: ${method.name}/budget${method.budget}/seed${seed}
  sweeper:
    params:
      method: random,novelty,shiv,shiv_code_b,qbc,ensemble,safedagger,knn
      method.budget: 0.05,0.15,0.4
      seed: range(0,8)

# Every selector runs all 10 iterations (not the paper's stop rule, which Fig. 4 keeps): under
# that rule 3 of these 8 trials stop at D0 with the default demonstrator (docs/domains.md,
# "Grasping's stop rule"), so selectors and random would get different numbers of iterations.
domain:
  stop_cost: null
