# CSV + Weights & Biases + TensorBoard (see wandb.yaml and tensorboard.yaml).
csv: true
wandb:
  project: srl-priors
  entity: null
  tags: []
  log_images: true
tensorboard:
  log_images: true
