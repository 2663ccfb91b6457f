# A long-horizon driving scenario past one machine's exact kernels: 20 iterations of
# 5,000-frame roll-outs (about eight laps each) after the paper's 1,200-frame D0, so DAgger's
# D reaches 101,200 states and SHIV's passes the exact path's threshold early
# (domain.kernel.approx=auto switches to the Nystroem path above 8,000 rows; one log line).
# Meant for domain=driving: shiv-run -m domain=driving scale=long method=dagger,shiv
defaults:
  - /schema/scale/scale@_here_
  - _self_

name: long
iterations: 20
horizon: 5000
demo_episodes: 1
demo_horizon: 1200
