# @package _global_
# Column "vae_srlzoo" (issue 38; a column of sweeps/table2.yaml and table3.yaml): vae.yaml with srl-zoo's VAE loss
# (compat=srlzoo + conf/compat_method/srlzoo_vae.yaml, docs/methods.md): both terms summed over the batch, the
# reconstruction weighted 0.5e-6 against the KL's 1; KNN-MSE also its way.
defaults:
  - /experiment/cols/vae@_here_
  - override /method: vae
  - override /compat: srlzoo
column: vae_srlzoo
