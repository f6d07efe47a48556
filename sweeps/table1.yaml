# Table 1 of the paper: Mobile Robot (dataset 1), 2-D state. `make table T=1 PROFILE=cpu`
# The "5Priors" columns use the dataset's default reference point (dataset.reference: corner).
name: table1
table: 1                      # the paper's table number (method names below are those of paper_tables.csv)
dataset: mobile_robot
columns:                      # in the paper's order: our column (conf/experiment/cols/<column>.yaml) -> paper method
  - {column: ground_truth, paper: ground_truth, floor: true}  # the KNN-MSE floor: every ratio divides by it
  - {column: supervised, paper: supervised}
  - {column: priors4_freeze3, paper: priors4_freeze3}
  - {column: priors5_freeze3, paper: priors5_freeze3}
  - {column: autoencoder, paper: autoencoder}
  - {column: priors5_freeze0, paper: priors5_freeze0}
  - {column: priors5_ref_random, paper: null}  # the paper's random reference location (its text, no number)
  - {column: pixels, paper: null}       # not in the paper (#8): raw image, 16 px (conf/method/pixels.yaml)
  - {column: pca, paper: null}          # not in the paper (#8): PCA of the training images (conf/method/pca.yaml)
  - {column: pretrained_pca, paper: null}  # not in the paper (#18): frozen ImageNet Lite0 features + PCA
  - {column: inverse, paper: null}      # not in the paper (#19): srl-zoo's inverse model alone
  - {column: forward_inverse, paper: null}  # not in the paper (#19): forward + inverse models
  - {column: reward_inverse, paper: null}   # not in the paper (#19): reward + inverse models
  - {column: vae, paper: null}          # not in the paper (#19): variational autoencoder (conf/method/vae.yaml)
  - {column: split_ae_inverse_reward, paper: null}  # not in the paper (#19): the S-RL Toolbox's split (state_dim 2: 1 AE + 1 shared inverse/reward)
  - {column: priors5_inverse, paper: null}  # not in the paper (#19): the five priors + an inverse model
seeds: [0, 1, 2, 3, 4]        # the reported seeds (docs/results); development seeds are 100 and up
profiles:                     # overrides per profile (python -m sweeps.run table1 profile=<name>)
  cpu: [profile=cpu]
  paper: [profile=paper, trainer=gpu]
  pretrained: [profile=pretrained]  # EfficientNet-Lite0 ImageNet (#18), CPU
overrides: []                 # extra overrides for every job of this table
