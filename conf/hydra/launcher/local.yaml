# submitit's local executor (the local variant of the Slurm path): every job of the multirun is submitted as
# its own process on this machine through submitit, with the same pickled job code, folders and logs that
# `hydra/launcher=slurm` sends to a cluster; the launching process waits for all of them.
# Use with `hydra/launcher=local` (sweeps.run: `launcher=local`). All jobs start at once.
defaults:
  - submitit_local
  - _self_

_target_: hydra_plugins.hydra_submitit_launcher.submitit_launcher.LocalLauncher
timeout_min: 60            # wall-clock limit per job, minutes
gpus_per_node: 0           # GPUs per job (CUDA_VISIBLE_DEVICES is set by submitit)
tasks_per_node: 1
cpus_per_task: 1
submitit_folder: ${hydra.sweep.dir}/.submitit/%j   # submitit's pickles and each job's stdout/stderr logs
