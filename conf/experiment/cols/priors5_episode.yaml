# @package _global_
# Column "5 priors + episode prior" (not in the paper; issue #8 §6): srl-zoo's answer to the per-sequence
# clustering (araffin/srl-zoo, losses.episodePriorLoss): a discriminator learns whether two states come from the
# same sequence and the encoder gets its reversed gradient.  Weight 1, as the paper's priors; partial freeze.
defaults:
  - override /method: priors
  - override /priors: five
backbone:
  freeze: ${partial_freeze}
priors:
  weights:
    episode: 1.0
column: priors5_episode
