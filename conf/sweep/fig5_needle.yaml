# @package _global_
# Fig. 5: needle insertion, 40 start poses x {DAgger, SHIV}, 20 iterations (paper Sec. VI-A.3).
#   shiv-run -m sweep=fig5_needle            (add hydra/launcher=joblib to use every core)
# When the sweep ends, fig5_needle.{csv,png} and fig5_needle_reduction.csv are written to the
# sweep directory (or re-drawn any time: shiv-aggregate fig5_needle <sweep dir>).
# SHIV's random control, matched per iteration to this sweep's SHIV runs on the
# same seeds; run it after the sweep, into the same directory (python -m
# shiv.experiments.reproduce does this for you):
#   shiv-run -m sweep=fig5_needle method=random hydra.sweeper.params.method=random \
#     hydra.sweep.dir=DIR method.match_dir=DIR/shiv
defaults:
  - common/artifact
  - override /domain: needle

# What the figure reads (studies/evaluation_cuts.py, rule 1): every iteration's evaluation of
# every method, and the audit of SHIV's runs only (the audit rows and the Findings' audit
# sentence); DAgger's and the random control's audits are read by nothing.
audit: ${shiv_method_in:shiv}

hydra:
  sweeper:
    params:
      method: dagger,shiv
      seed: range(0,40)
