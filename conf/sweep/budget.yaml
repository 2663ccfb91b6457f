# @package _global_
# Equal-budget learning curves on any domain, yours too: every selector that fits the domain's
# policy (shiv.app.methods.budget_methods: confidence for a classifier only; dagger left out,
# it asks at random under a budget) asks the same share b of each roll-out (method.budget=b:
# its round(b x T) highest-scoring states at every online iteration), beside random asking a
# random share b, the reference. The question: does a selector's choice of states beat
# asking as many random ones, on your task?
#   shiv-run -m sweep=budget domain=needle
#   shiv-run -m --config-dir examples sweep=budget domain=point_reach scale=quick
#   ... hydra.sweeper.params.seed='range(0,5)' hydra.sweeper.params.method.budget=0.1
# When it ends, the table of each selector minus random (paired by seed, with a 95 % bootstrap
# interval) is printed, and the curves, points and figure are written to the sweep directory
# (budget_<domain>.csv, _points.csv, _vs_random.csv, .png), as the reproduction's
# budget_<domain> artifacts.
progress: false

hydra:
  sweep:
    dir: outputs/sweeps/budget_${domain.name}/${now:%Y-%m-%d_%H-%M-%S}
    subdir: ${method.name}/budget${method.budget}/seed${seed}
  sweeper:
    params:
      method: ${shiv_budget_methods:${policy.kind}}
      method.budget: 0.05,0.15,0.4
      seed: range(0,20)
  callbacks:
    budget_table:
      _target_: shiv.experiments.pipeline.budget_table.EqualBudgetTable
