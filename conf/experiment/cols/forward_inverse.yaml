# @package _global_
# Column "forward_inverse" (not in the paper; issue 19): srl-zoo's forward + inverse models on one state: a linear
# head predicts s_t+1 - s_t from (s_t, a_t) (MSE) and another the action from (s_t, s_t+1).  Weights 1, partial freeze.
defaults:
  - override /method: priors
  - override /priors: inverse
backbone:
  freeze: ${partial_freeze}
priors:
  weights:
    forward: 1.0
    inverse: 1.0
column: forward_inverse
