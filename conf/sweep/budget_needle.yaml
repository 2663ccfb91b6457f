# @package _global_
# Equal-budget learning curves (needle): every selector asks the same share b of each roll-out
# (method.budget=b: its round(b x T) highest-scoring states at every online iteration), on
# the first 20 of Fig. 5's 40 start poses.
# Random at the same budget is the reference: it asks a random share b.
# No confidence: it needs a classifier's decision boundary, and these controls are continuous.
# The question: does a selector's choice of states beat asking as many random ones?
#   shiv-run -m sweep=budget_needle hydra/launcher=joblib
defaults:
  - common/artifact
  - override /domain: needle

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
      seed: range(0,20)
