# No training: the top state_dim principal components of the training images (block-averaged to
# `resolution` px per side), fitted on the training sequences' frames only, applied to every frame.
# See srl/methods/fixed.py.
name: pca
resolution: 32
