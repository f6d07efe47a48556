# @package _global_
# Column "inverse" (not in the paper; issue 19): srl-zoo's inverse model alone: a linear head predicts the action
# between t and t+1 from (s_t, s_t+1) (cross-entropy over the action ids on datasets 1-2, MSE on the action vector
# on 3-4; srl/priors/model_losses.py).  Weight 1, partial freeze as the priors columns.
defaults:
  - override /method: priors
  - override /priors: inverse
backbone:
  freeze: ${partial_freeze}
priors:
  weights:
    inverse: 1.0
column: inverse
