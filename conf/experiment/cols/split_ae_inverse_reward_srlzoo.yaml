# @package _global_
# Column "split_ae_inverse_reward_srlzoo" (issue 38; a column of sweeps/table2.yaml and table3.yaml): split_ae_inverse_reward.yaml
# with srl-zoo's definitions (compat=srlzoo, docs/methods.md): reconstruction of frame t + frame t+1, the reward
# model's two classes of the reward at t (refused on dataset 1), inverse weight 2; KNN-MSE also its way.
defaults:
  - /experiment/cols/split_ae_inverse_reward@_here_
  - override /method: priors
  - override /compat: srlzoo
column: split_ae_inverse_reward_srlzoo
