# srl-rl: PPO on a dataset's own task with one observation type (docs/rl.md).
#   srl-rl                                                      # ground truth on dataset 2's task
#   srl-rl obs=learned run=outputs/train/static_button_distractors/priors/<time>
#   srl-rl obs=pixels | obs=random     env=mobile_robot     total_steps=200000 seed=1
defaults:
  - env: static_button_distractors
  - obs: ground_truth
  - _self_

run: null              # obs=learned: an srl-train run folder (any method with an encoder)
total_steps: 100000    # PPO budget in environment steps (all envs together)
seed: 0                # PPO and training-env seed (env i of the vector starts from seed 1000*seed + i)
n_envs: 2              # parallel environments
vec_env: subproc       # subproc (one process per env) | dummy (all in this process)
threads: 1             # torch threads of this process (the PPO updates; the frozen encoder with encode=main)
env_threads: 1         # torch threads of each env worker (the frozen encoder with encode=worker)
encode: main           # obs=learned/random: main (the envs' frames as one batch in this process; measured
                       # faster, docs/rl.md) | worker (each env worker encodes its own frame)
normalize_obs: true    # running mean/std of the (non-pixel) observations (VecNormalize), frozen for evaluation
progress_bar: true
ppo:                   # stable_baselines3.PPO keyword arguments
  learning_rate: 3.0e-4
  n_steps: 256         # steps per env per update
  batch_size: 64
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.01
eval:                  # the fixed evaluation: the same start states for every run
  episodes: 20
  seed: 1000000        # episode i starts from reset(seed=eval.seed + i)
  deterministic: true
  every_steps: 0       # > 0: also evaluate every so many steps during training (rl.json "curve")
column: null           # table column recorded in rl.json (null: the obs type, or the run's method for obs=learned)
run_dir: ${hydra:runtime.output_dir}

hydra:
  run:
    dir: outputs/rl/${env.name}/${obs.name}/${now:%Y-%m-%d_%H-%M-%S}
  sweep:
    dir: multirun/rl/${now:%Y-%m-%d_%H-%M-%S}
    subdir: ${hydra.job.num}_${hydra.job.override_dirname}
  job:
    chdir: false
