# Kernel ridge regression (continuous controls; paper Sec. VI-A.2, VI-A.3).
defaults:
  - /schema/policy/policy@_here_
  - _self_

name: kernel_ridge
kind: regressor
estimator:
  _target_: sklearn.kernel_ridge.KernelRidge
  kernel: rbf
