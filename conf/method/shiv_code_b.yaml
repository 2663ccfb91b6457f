# SHIV as the authors' grasping code (B) ran it: eps is computed, but a stale loop index marks
# only the last state of D as misclassified, so D_r holds at most that one state and g_r
# carves out (almost) nothing: SHIV is g_s alone, the one-class SVM of Eq. 5 on D.
# Its own option (not shiv with method.carve_out=last_state) so that a sweep can run it beside
# SHIV as the text defines it: its runs are named shiv_code_b in results.csv and sweep folders.
defaults:
  - /schema/method/shiv_code_b@_here_
  - _self_

_target_: shiv.selectors.SHIV
carve_out: last_state
