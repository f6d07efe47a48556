# The RL table on dataset 2 (issue 11): PPO on static_button_distractors' own task (touch the button), one
# observation type per column, 3 seeds.  `make rl-table`  =  `python -m sweeps.run rl_table2`
# Stage 1 trains the learned columns' representations with the table-2 sweep (or reuse=<table2 sweep folder>);
# stage 2 runs one srl-rl job per column x seed, two at a time, seed by seed. docs/rl.md, "The RL table".
name: rl_table2
kind: rl
env: static_button_distractors      # conf/env/
# Budget (env steps, all envs together), measured on dev seeds (docs/rl.md, "Budget"): ground truth's fixed
# evaluation reaches success rate >= 0.8 from ~72k steps on dev seeds 101 and 102 (0.85 / 0.85 at 81920; 0.8 / 0.7
# at 61440) and 0.85 at ~51k on dev seed 100; the random encoder 0.05.  81920 = 160 PPO updates of 2 x 256 steps.
total_steps: 81920
# srl-rl jobs at once: two 2-env jobs ran at 127 + 126 env steps/s together vs ~200 for one job alone (docs/rl.md)
jobs: 2
representations:                    # stage 1: `python -m sweeps.run <sweep> columns=<train columns> seeds=...`
  sweep: table2                     # sweeps/table2.yaml (static_button_distractors, profile cpu by default)
columns:
  # column: the RL table's; obs: conf/obs/; train: the table-2 column whose srl-train run of the same seed
  # is the frozen encoder (obs=learned); overrides: srl-rl overrides of this column only
  - {column: ground_truth, obs: ground_truth}          # the true hand xyz: the ceiling
  - {column: priors5, obs: learned, train: priors5_freeze3}
  - {column: autoencoder, obs: learned, train: autoencoder}
  - {column: pixels, obs: pixels}                      # the 64 px frame, SB3's CnnPolicy (end to end)
  - {column: random, obs: random}                      # a random frozen small CNN: the floor
  # srl-zoo's model losses and the S-RL Toolbox's split state (not in the paper, #19); stage 1 trains them as table 2's
  # columns of the same name (drop them with columns=... for the paper's five)
  - {column: inverse, obs: learned, train: inverse}
  - {column: forward_inverse, obs: learned, train: forward_inverse}
  - {column: reward_inverse, obs: learned, train: reward_inverse}
  - {column: vae, obs: learned, train: vae}
  - {column: split_ae_inverse_reward, obs: learned, train: split_ae_inverse_reward}
  - {column: priors5_inverse, obs: learned, train: priors5_inverse}
seeds: [0, 1, 2]
overrides: []                       # srl-rl overrides of every job (e.g. eval.every_steps=10240)
