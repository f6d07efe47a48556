# @package _global_
# Column "reward_inverse" (not in the paper; issue 19): srl-zoo's reward model (the class of the reward at t+1 from
# (s_t, s_t+1), a small MLP, cross-entropy) + the inverse model, on one state.  Weights 1, partial freeze.
defaults:
  - override /method: priors
  - override /priors: inverse
backbone:
  freeze: ${partial_freeze}
priors:
  weights:
    reward: 1.0
    inverse: 1.0
column: reward_inverse
