# Smoke RL sweep (a few minutes on 2 cores): the plumbing of rl_table2 at a size that means nothing.
# Stage 1 is the smoke sweep (tiny_button, debug=fast); 8-step episodes, 256 PPO steps, 2 evaluation episodes.
#   python -m sweeps.run rl_smoke [data_root=...]
name: rl_smoke
kind: rl
env: static_button_distractors
total_steps: 256
representations:
  sweep: smoke                      # sweeps/smoke.yaml: tiny_button, debug=fast
columns:
  - {column: ground_truth, obs: ground_truth}
  - {column: priors5, obs: learned, train: priors5_freeze3}
  - {column: random, obs: random}
seeds: [0]
overrides: [env.max_steps=8, ppo.n_steps=64, ppo.batch_size=64, ppo.n_epochs=2, eval.episodes=2]
