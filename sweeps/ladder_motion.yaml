# Distractor-motion ladder (issue 37, the paper's explanation of dataset 3): dataset 2's scene, the cubes' and lever's
# per-frame random walk from still (placed anew per sequence) to dataset 2's own step (fraction 1).
# `python -m sweeps.run ladder_motion profile=cpu seeds=0,1,2`
kind: ladder
name: ladder_motion
dataset: static_button_distractors
knob: distractor step (fraction of dataset 2's 0.12 m, 0.4 rad)
levels:
  - {level: 0, value: 0.0, scene_kwargs: {distractor_step: 0.0, lever_step: 0.0}}  # still within a sequence
  - {level: 1, value: 0.25, scene_kwargs: {distractor_step: 0.03, lever_step: 0.1}}  # scene version 1's steps
  - {level: 2, value: 0.5, scene_kwargs: {distractor_step: 0.06, lever_step: 0.2}}
  - {level: 3, value: 1.0, scene_kwargs: {distractor_step: 0.12, lever_step: 0.4}, reuse: 2}  # = dataset 2
columns:
  - {column: ground_truth, paper: ground_truth, floor: true}  # the KNN-MSE floor: every ratio divides by it
  - {column: supervised, paper: supervised}
  - {column: priors4_freeze3, paper: priors4}
  - {column: priors5_freeze3, paper: priors5}
  - {column: priors5_episode, paper: null}
  - {column: autoencoder, paper: autoencoder}
  - {column: pixels, paper: null}
  - {column: pca, paper: null}
claims: [motion]  # the paper's explanation this ladder tests (sweeps/ladder_findings.py)
# the columns the findings (sweeps/ladder_findings.py, docs/results/ladders.md) are about
roles: {four: priors4_freeze3, five: priors5_freeze3, episode: priors5_episode, baselines: [autoencoder, pixels]}
seeds: [0, 1, 2]
profiles:
  cpu: [profile=cpu]
  pretrained: [profile=pretrained]
overrides: []
