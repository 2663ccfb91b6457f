# Linear SVM (discrete controls; paper Sec. VI-A.1: slack penalty 0.01) solved in its dual on
# the linear Gram matrix (fast when n << d, e.g. driving's 27,225 HOG features). A run should
# pass one shiv.policies.gram_svm.GramCache per run as estimator.gram_cache (set by the runner).
defaults:
  - /schema/policy/policy@_here_
  - _self_

name: gram_linear_svm
kind: classifier
estimator:
  _target_: shiv.policies.gram_svm.GramLinearSVC
  C: 0.01
