# Linear SVM (discrete controls; paper Sec. VI-A.1: slack penalty 0.01).
defaults:
  - /schema/policy/policy@_here_
  - _self_

name: linear_svm
kind: classifier
estimator:
  _target_: sklearn.svm.LinearSVC
  C: 0.01
