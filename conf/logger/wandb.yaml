# CSV + Weights & Biases. Offline (real run files under <run_dir>/wandb) unless WANDB_MODE=online.
csv: true
wandb:
  project: srl-priors
  entity: null
  tags: []
  log_images: true
tensorboard: null
