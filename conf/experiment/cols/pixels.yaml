# @package _global_
# Column "pixels" (not in the paper; issue #8): a representation with no training, the bar the priors must clear.
# See conf/method/pixels.yaml and srl/methods/fixed.py.
defaults:
  - override /method: pixels
column: pixels
