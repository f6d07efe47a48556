# Smoke sweep (about a minute on 2 cores): the tiny static-button preset (generated on first use),
# three columns, one seed, two epochs of two batches. `python -m sweeps.run smoke`
# Its cells are compared with table 2 (same scene), which is meaningless at this size: it checks the plumbing.
name: smoke
table: 2
dataset: tiny_button
columns:
  - {column: ground_truth, paper: ground_truth, floor: true}  # the KNN-MSE floor: every ratio divides by it
  - {column: priors5_freeze3, paper: priors5}
  - {column: supervised, paper: supervised}
seeds: [0]
profiles:
  cpu: [profile=cpu]
  paper: [profile=paper, trainer=gpu]
overrides: [debug=fast]
