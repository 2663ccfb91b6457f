# Distance from the decision hyperplane (paper Fig. 2a); classifiers only.
defaults:
  - /schema/method/confidence@_here_
  - _self_
