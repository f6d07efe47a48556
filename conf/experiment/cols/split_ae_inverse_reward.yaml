# @package _global_
# Column "split_ae_inverse_reward" (not in the paper; issue 19): the S-RL Toolbox's best representation (Raffin et
# al. 2018): an autoencoder (reconstruction), an inverse model and a reward model, each on its own slice of the state
# (priors.split); the whole state is what the metrics and the RL policy read.  Weights 1, partial freeze.
# The split follows state_dim (the dataset's): 3 (datasets 2-4) is the Toolbox's 1/1/1; 2 (dataset 1) is 1 dimension
# for the reconstruction and 1 shared by the inverse and reward models (the two that need the robot's position, while
# the reconstruction spends its dimension on whatever dominates the image).  Another state_dim: set priors.split
# (or add a d<state_dim> entry).
defaults:
  - override /method: priors
  - override /priors: inverse
backbone:
  freeze: ${partial_freeze}
priors:
  weights:
    reconstruction: 1.0
    inverse: 1.0
    reward: 1.0
  split_at_state_dim:
    d2: {reconstruction: 1, inverse: 1, reward: inverse}
    d3: {reconstruction: 1, inverse: 1, reward: 1}
  split: ${oc.select:'priors.split_at_state_dim.d${state_dim}','no entry of priors.split_at_state_dim for this state_dim'}
column: split_ae_inverse_reward
