# @package _global_
# Column "pca" (not in the paper; issue #8): a representation with no training, the bar the priors must clear.
# See conf/method/pca.yaml and srl/methods/fixed.py.
defaults:
  - override /method: pca
column: pca
