# No robotic prior: srl-zoo's inverse model alone (weight 1), the base of the columns made of srl-zoo's model losses
# (inverse, forward_inverse, reward_inverse, split_ae_inverse_reward), which add their own weights.
defaults:
  - five
  - _self_
name: inverse
weights:
  temporal: 0.0
  proportionality: 0.0
  repeatability: 0.0
  causality: 0.0
  reference_point: 0.0
  inverse: 1.0
