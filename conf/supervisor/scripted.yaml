# The supervisor is a program (the default): each domain's scripted expert labels the states
# the selector flags (driving: a look-ahead search; grasping: the scripted reach with human-like
# noise; needle: its planner). results.csv's time_labelling_s is then 0: a program's labels
# cost nobody's time (its compute time is time_supervisor_s).
defaults:
  - /schema/supervisor/supervisor@_here_
  - _self_

name: scripted
