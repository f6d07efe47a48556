# The RL table's five-prior and autoencoder columns from the pretrained profile's representations (issue 18):
# the same task, budget and seeds as sweeps/rl_table2.yaml; the frozen encoders are table 2's srl-train runs under
# profile=pretrained (EfficientNet-Lite0, ImageNet weights, 128 px; conf/profile/pretrained.yaml).
#   python -m sweeps.run rl_table2_pretrained [reuse=<a table2 profile=pretrained sweep folder with seeds 0-2>]
# Its rl-results.csv rows are added to docs/results/rl-table2.csv (columns priors5_pretrained, autoencoder_pretrained).
name: rl_table2_pretrained
kind: rl
env: static_button_distractors
total_steps: 81920
jobs: 2
representations:
  sweep: table2
  profile: pretrained
columns:
  - {column: priors5_pretrained, obs: learned, train: priors5_freeze3}
  - {column: autoencoder_pretrained, obs: learned, train: autoencoder}
seeds: [0, 1, 2]
overrides: []
