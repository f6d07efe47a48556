# @package _global_
# Column "inverse_srlzoo" (issue 38; a column of sweeps/table2.yaml and table3.yaml): the column inverse.yaml with srl-zoo's
# definitions (compat=srlzoo, docs/methods.md): the inverse model at srl-zoo's weight 2; KNN-MSE also its way.
defaults:
  - /experiment/cols/inverse@_here_
  - override /method: priors
  - override /compat: srlzoo
column: inverse_srlzoo
