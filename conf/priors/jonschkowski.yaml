# Four priors with Jonschkowski's weights (temporal 1, causality 1, proportionality 5, repeatability 5).
defaults:
  - five
  - _self_
name: jonschkowski
weights:
  proportionality: 5.0
  repeatability: 5.0
  causality: 1.0
  reference_point: 0.0
