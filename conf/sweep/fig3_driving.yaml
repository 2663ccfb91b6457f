# @package _global_
# Fig. 3: driving on HOG features, 40 tracks x {DAgger, SHIV}, 6 iterations (paper Sec. VI-A.1).
#   shiv-run -m sweep=fig3_driving hydra/launcher=joblib
# SHIV's random control, matched per iteration to this sweep's SHIV runs on the
# same seeds; run it after the sweep, into the same directory (python -m
# shiv.experiments.reproduce does this for you):
#   shiv-run -m sweep=fig3_driving method=random hydra.sweeper.params.method=random \
#     hydra.sweep.dir=DIR method.match_dir=DIR/shiv
defaults:
  - common/artifact
  - override /domain: driving

# What the figure reads (studies/evaluation_cuts.py, rule 1): every iteration's evaluation of
# every method, and the audit of SHIV's runs only (the audit rows and the Findings' audit
# sentence); DAgger's and the random control's audits are read by nothing.
audit: ${shiv_method_in:shiv}

hydra:
  sweeper:
    params:
      method: dagger,shiv
      seed: range(0,40)
