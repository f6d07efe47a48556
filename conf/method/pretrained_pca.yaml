# No training: the frozen features of an ImageNet-pretrained encoder (every child frozen, global average pooling:
# 1280 values for EfficientNet-Lite0) reduced by PCA to state_dim, fitted on the training frames only; the way
# frozen visual representations (R3M-style) are used off the shelf. See srl/methods/pretrained_pca.py.
name: pretrained_pca
backbone: efficientnet_lite0   # a backbone with pretrained weights (conf/backbone/)
pretrained: true               # true: the installed ImageNet weights; or a local weights file
normalize: imagenet
pool_size: 1                   # 1: global average pooling; 2: 2 x 2 pooled maps (4x the features)
