# Denoising autoencoder: same encoder to state_dim, decoder of 5 transposed convolutions, Gaussian input noise.
name: autoencoder
noise_std: 0.1         # in normalised-image units
batch_size: 20         # frames per step (the paper: 20)
min_steps: 3000        # train at least this many optimizer steps: epochs = max(epochs, ceil(min_steps / steps an
                       # epoch)). At 20 frames a step, 15 epochs of dataset 1 are 585 steps, and the small robot is
                       # absent from every reconstruction; its training reconstruction loss stops falling near
                       # 2 000 steps (dev seeds 100-101, docs/results/README.md). Dataset 1 has 39 steps an epoch
                       # (77 epochs), dataset 2 189 (16); datasets 3-4 already pass 3 000 in 15.  0 turns it off;
                       # a shortened epoch (trainer.limit_train_batches) turns it off too.
pixel_weighting: false # true: error weighted per pixel by (its std over the training frames + 0.02),
                       # so that a small moving object counts (srl.baselines.pixel_weights; #8 §5: with the plain
                       # MSE the mobile robot vanishes from the reconstructions).  Off by default (proposal).
