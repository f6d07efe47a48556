# CSV metrics in <run_dir>/csv/metrics.csv (always on).
csv: true
wandb: null
tensorboard: null
