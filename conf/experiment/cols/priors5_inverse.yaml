# @package _global_
# Column "5 priors + inverse model" (not in the paper; issue 19): the five priors (conf/priors/five.yaml) and
# srl-zoo's inverse model on the same state.  Inverse weight 1; partial freeze as the priors columns.
defaults:
  - override /method: priors
  - override /priors: five
backbone:
  freeze: ${partial_freeze}
priors:
  weights:
    inverse: 1.0
column: priors5_inverse
