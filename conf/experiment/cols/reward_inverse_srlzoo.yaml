# @package _global_
# Column "reward_inverse_srlzoo" (issue 38; a column of sweeps/table2.yaml and table3.yaml): reward_inverse.yaml with srl-zoo's
# definitions (compat=srlzoo, docs/methods.md): the reward model's two classes of the reward at t (-1 -> 0; refused
# on dataset 1's rewards {-1, 0, 10}), inverse weight 2, reward 1; KNN-MSE also its way.
defaults:
  - /experiment/cols/reward_inverse@_here_
  - override /method: priors
  - override /compat: srlzoo
column: reward_inverse_srlzoo
