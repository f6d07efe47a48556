# @package _global_
# compat=srlzoo with method=vae: srl-zoo's VAE loss (generationLoss + kullbackLeiblerLoss, araffin/srl-zoo
# losses/losses.py): both terms summed over the batch's frames, the reconstruction weighted 0.5e-6 against the KL's 1.
method:
  reconstruction_weight: 0.5e-6
  reduction: sum
  perceptual_weight: 1.0e-6   # with method.perceptual_dae (DARLA): srl-zoo's losses_weights_dict['perceptual']
