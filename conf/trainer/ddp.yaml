# One job on several devices with DDP (Lightning starts one process per device; the training batches are
# split over the ranks, the validation KNN-MSE is computed on all validation frames gathered from every rank,
# and rank 0 alone writes metrics.json, states.npz and plots). Avoid inside a Hydra multirun with the joblib
# launcher. GPUs of one node: `srl-train trainer=ddp` (all visible GPUs) or trainer.devices=N;
# on CPU (gloo; what the tests run): `srl-train trainer=ddp trainer.accelerator=cpu trainer.devices=2`.
# Under Slurm: hydra.launcher.gpus_per_node=N hydra.launcher.tasks_per_node=N (docs/cluster.md).
defaults:
  - default
  - _self_
accelerator: gpu
devices: -1
strategy: ddp
