# @package _global_
# Column "priors5_inverse_srlzoo" (issue 38; a column of sweeps/table2.yaml and table3.yaml): priors5_inverse.yaml with srl-zoo's
# definitions where srl-zoo has the loss (compat=srlzoo, docs/methods.md): its four priors at weight 1 each (ours:
# causality 3) and the inverse model at 2; the reference-point prior has no srl-zoo counterpart and keeps ours.
defaults:
  - /experiment/cols/priors5_inverse@_here_
  - override /method: priors
  - override /compat: srlzoo
column: priors5_inverse_srlzoo
