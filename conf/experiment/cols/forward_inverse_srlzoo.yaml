# @package _global_
# Column "forward_inverse_srlzoo" (issue 38; a column of sweeps/table2.yaml and table3.yaml): forward_inverse.yaml with srl-zoo's
# definitions (compat=srlzoo, docs/methods.md): srl-zoo's weights, inverse 2 against forward 1; KNN-MSE also its way.
defaults:
  - /experiment/cols/forward_inverse@_here_
  - override /method: priors
  - override /compat: srlzoo
column: forward_inverse_srlzoo
