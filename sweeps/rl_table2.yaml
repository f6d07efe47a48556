# The RL table on dataset 2 (issue 11): PPO on static_button_distractors' own task (touch the button), one
# observation type per column, 3 seeds.  `make rl-table`  =  `python -m sweeps.run rl_table2`
# Stage 1 trains the learned columns' representations with the table-2 sweep (or reuse=<table2 sweep folder>);
# stage 2 runs one srl-rl job per column x seed, one at a time. docs/rl.md, "The RL table".
name: rl_table2
kind: rl
env: static_button_distractors      # conf/env/
# Budget (env steps, all envs together). Measured (docs/rl.md, dev seed 100): ground truth reaches success
# rate 0.85 at ~51k steps (0.75 at 41k), the random encoder 0.05; 60k leaves a margin above 51k.
total_steps: 60000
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
seeds: [0, 1, 2]
overrides: []                       # srl-rl overrides of every job (e.g. eval.every_steps=10240)
