# Static-distractor ladder (issue 37): dataset 3's scene, the second arm from absent to dataset 3's per-sequence pose.
# `python -m sweeps.run ladder_static profile=cpu seeds=0,1,2`; sweeps/ladder.py, sim/scenes/arm.py ("Severity knobs")
kind: ladder
name: ladder_static
dataset: complex_3d
knob: second-arm pose spread
levels:
  - {level: 0, value: null, scene_kwargs: {second_arm: false}}     # no second arm (dataset 3's camera, actions, sizes)
  - {level: 1, value: 0.0, scene_kwargs: {second_arm_spread: 0.0}}  # one pose shared by every sequence
  - {level: 2, value: 0.333, scene_kwargs: {second_arm_spread: 0.3333333333333333}}
  - {level: 3, value: 0.667, scene_kwargs: {second_arm_spread: 0.6666666666666666}}
  - {level: 4, value: 1.0, scene_kwargs: {second_arm_spread: 1.0}, reuse: 3}  # = dataset 3 (same data)
columns:
  - {column: ground_truth, paper: ground_truth, floor: true}  # the KNN-MSE floor: every ratio divides by it
  - {column: supervised, paper: supervised}
  - {column: priors4_freeze3, paper: priors4}
  - {column: priors5_freeze3, paper: priors5}
  - {column: priors5_episode, paper: null}
  - {column: autoencoder, paper: autoencoder}
  - {column: pixels, paper: null}
  - {column: pca, paper: null}
# the columns the findings (sweeps/ladder_findings.py, docs/results/ladders.md) are about
claims: [break, repair]  # the paper's robustness claims this ladder tests (sweeps/ladder_findings.py)
roles: {four: priors4_freeze3, five: priors5_freeze3, episode: priors5_episode, baselines: [autoencoder, pixels]}
seeds: [0, 1, 2]
profiles:
  cpu: [profile=cpu]
  pretrained: [profile=pretrained]  # issue 37: supervised, four and five priors (columns=...)
# the columns reported under a profile, where not all of them (the findings' completeness check, ladders.md)
report_columns:
  pretrained: [ground_truth, supervised, priors4_freeze3, priors5_freeze3]
overrides: []
