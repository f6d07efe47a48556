# No prior: every weight 0, for the columns made of srl-zoo's model losses only (inverse, forward, reward,
# reconstruction); they set their own weights.
defaults:
  - five
  - _self_
name: none
weights:
  temporal: 0.0
  proportionality: 0.0
  repeatability: 0.0
  causality: 0.0
  reference_point: 0.0
