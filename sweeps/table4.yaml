# Table 4 of the paper: Colorful75 (dataset 4, domain randomisation). `make table T=4 PROFILE=cpu`
# Two reference points for the fifth prior: the button (RP:But.) and the common start pose (RP:Beg.).
name: table4
table: 4
dataset: colorful75
columns:
  - {column: ground_truth, paper: ground_truth, floor: true}  # the KNN-MSE floor: every ratio divides by it
  - {column: supervised, paper: supervised}
  - {column: autoencoder, paper: autoencoder}
  - {column: priors5_ref_button, paper: priors5_ref_button}
  - {column: priors5_ref_begin, paper: priors5_ref_begin}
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
seeds: [0, 1, 2, 3, 4]        # reported seeds; ~16 min a seed on 2 cores: run it in pieces (seeds=0,1,2, then 3,4) and `srl-collect A B`
profiles:
  cpu: [profile=cpu]
  paper: [profile=paper, trainer=gpu]
  pretrained: [profile=pretrained]  # EfficientNet-Lite0 ImageNet (#18), CPU
overrides: []
