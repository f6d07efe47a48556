# Table 3 of the paper: Complex 3D (dataset 3). `make table T=3 PROFILE=cpu`
# The paper's "4Priors"/"5Priors" columns have 3 frozen ResNet layers (our *_freeze3 columns).
name: table3
table: 3
dataset: complex_3d
columns:
  - {column: ground_truth, paper: ground_truth, floor: true}  # the KNN-MSE floor: every ratio divides by it
  - {column: supervised, paper: supervised}
  - {column: priors4_freeze3, paper: priors4}
  - {column: priors5_freeze3, paper: priors5}
  - {column: autoencoder, paper: autoencoder}
  - {column: priors5_freeze0, paper: priors5_freeze0}
  - {column: priors4_episode, paper: null}  # not in the paper (#8): 4 priors + srl-zoo's episode prior
  - {column: priors5_episode, paper: null}  # not in the paper (#8): 5 priors + the episode prior
  - {column: pixels, paper: null}       # not in the paper (#8): raw image, 16 px (conf/method/pixels.yaml)
  - {column: pca, paper: null}          # not in the paper (#8): PCA of the training images (conf/method/pca.yaml)
  - {column: pretrained_pca, paper: null}  # not in the paper (#18): frozen ImageNet Lite0 features + PCA
  - {column: inverse, paper: null}      # not in the paper (#19): srl-zoo's inverse model alone
  - {column: forward_inverse, paper: null}  # not in the paper (#19): forward + inverse models
  - {column: reward_inverse, paper: null}   # not in the paper (#19): reward + inverse models
  - {column: vae, paper: null}          # not in the paper (#19): variational autoencoder (conf/method/vae.yaml)
  - {column: split_ae_inverse_reward, paper: null}  # not in the paper (#19): the S-RL Toolbox's split state (1/1/1)
  - {column: priors5_inverse, paper: null}  # not in the paper (#19): the five priors + an inverse model
  - {column: inverse_srlzoo, paper: null}  # not in the paper (#38): inverse with srl-zoo's definitions (compat=srlzoo)
  - {column: forward_inverse_srlzoo, paper: null}  # not in the paper (#38): forward_inverse with srl-zoo's definitions (compat=srlzoo)
  - {column: reward_inverse_srlzoo, paper: null}  # not in the paper (#38): reward_inverse with srl-zoo's definitions (compat=srlzoo)
  - {column: vae_srlzoo, paper: null}  # not in the paper (#38): vae with srl-zoo's definitions (compat=srlzoo)
  - {column: split_ae_inverse_reward_srlzoo, paper: null}  # not in the paper (#38): split_ae_inverse_reward with srl-zoo's definitions (compat=srlzoo)
  - {column: priors5_inverse_srlzoo, paper: null}  # not in the paper (#38): priors5_inverse with srl-zoo's definitions (compat=srlzoo)
seeds: [0, 1, 2, 3, 4]        # the reported seeds (docs/results); development seeds are 100 and up
profiles:
  cpu: [profile=cpu]
  paper: [profile=paper, trainer=gpu]
  pretrained: [profile=pretrained]  # EfficientNet-Lite0 ImageNet (#18), CPU
overrides: []
