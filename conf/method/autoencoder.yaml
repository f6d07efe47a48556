# Denoising autoencoder: same encoder to state_dim, decoder of 5 transposed convolutions, Gaussian input noise.
name: autoencoder
noise_std: 0.1         # in normalised-image units
batch_size: 20         # frames per step (the paper: 20)
pixel_weighting: false # true: error weighted per pixel by (its std over the training frames + 0.02),
                       # so that a small moving object counts (srl.baselines.pixel_weights; #8 §5: with the plain
                       # MSE the mobile robot vanishes from the reconstructions).  Off by default (proposal).
