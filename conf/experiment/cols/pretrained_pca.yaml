# @package _global_
# Column "pretrained_pca" (not in the paper; issue #18): no training, the frozen ImageNet features of
# EfficientNet-Lite0 reduced by PCA to state_dim: the representation a user would take off the shelf.
# See conf/method/pretrained_pca.yaml.
defaults:
  - override /method: pretrained_pca
column: pretrained_pca
