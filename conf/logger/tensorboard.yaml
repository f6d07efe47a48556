# CSV + TensorBoard (the local dashboard: `make dashboard`). Event files in <run_dir>/tensorboard/: the scalars,
# the config as hyper-parameters with the final metrics (HParams view), the figures as images at their step.
csv: true
wandb: null
tensorboard:
  log_images: true
