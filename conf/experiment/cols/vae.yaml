# @package _global_
# Column "vae" (not in the paper; issue 19): srl-zoo's variational autoencoder (conf/method/vae.yaml, beta 1; the
# state is the mean), same encoder and partial freeze as the autoencoder column.
defaults:
  - override /method: vae
backbone:
  freeze: ${partial_freeze}
column: vae
