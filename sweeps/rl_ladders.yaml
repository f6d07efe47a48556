# RL under distraction (issue 37): PPO on dataset 3's task at three points of the severity ladders, the env built
# with the point's scene options and the learned columns' encoders the ladders' own runs at that level.
#   python -m sweeps.run rl_ladders seeds=0,1,2 ladder_static=<ladder_static folder> \
#       ladder_randomization=<ladder_randomization folder> sweep_dir=multirun/rl_ladders-cpu data_root=data
# sweeps/rl_ladder.py; docs/results/ladders-protocol.md (how the budget was chosen)
name: rl_ladders
kind: rl_ladder
env: complex_3d                     # conf/env/complex_3d.yaml: dataset 3's task (continuous actions)
# Budget (env steps, all envs together) and action set: chosen on development seeds 100 and 101, ground truth at static
# level 0 (docs/results/ladders-protocol.md, "RL budget"): with continuous actions it reached 0.25 by 147 456 steps,
# so the dataset-2 moves (env.actions=discrete, below); with them the two seeds' mean peaks at 98 304 (0.75 and 0.80)
# and no later evaluation is higher. 98 304 = 192 PPO updates of 2 x 256 steps.
total_steps: 98304
jobs: 2                             # srl-rl jobs at once (each with n_envs=2 env processes), as rl_table2
profile: cpu                        # stage 1's profile (the encoders a ladder folder lacks)
points:
  - {point: static-L0, ladder: ladder_static, level: 0}                 # no second arm
  - {point: static-L4, ladder: ladder_static, level: 4}                 # = dataset 3
  - {point: randomization-L4, ladder: ladder_randomization, level: 4}   # dataset 4's randomisation amplitude
columns:
  - {column: ground_truth, obs: ground_truth, floor: true}              # the true hand xyz: the ceiling
  - {column: priors5, obs: learned, train: priors5_freeze3}
  - {column: autoencoder, obs: learned, train: autoencoder}
  - {column: priors5_inverse, obs: learned, train: priors5_inverse}     # the dataset-2 RL table's best anchor
  # the random encoder as an srl-train run (method untrained): the same frozen random CNN as obs=random, with its
  # KNN-MSE measured on the point's own frames
  - {column: random, obs: learned, train: untrained}
seeds: [0, 1, 2]
overrides: [env.actions=discrete]   # every job: dataset 2's 26 moves (srl/rl/actions.py)
