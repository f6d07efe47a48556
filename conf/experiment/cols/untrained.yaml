# @package _global_
# Column "untrained" (not in the paper; issue 37): the encoder freshly initialised under the job's seed, no training:
# the floor of a learned state. sweeps/rl_ladders.yaml's random-encoder column, so that its KNN-MSE is measured on the
# same frames its RL jobs see. See conf/method/untrained.yaml and srl/methods/fixed.py.
defaults:
  - override /method: untrained
column: untrained
