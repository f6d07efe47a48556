# Denoising autoencoder: same encoder to state_dim, decoder of 5 transposed convolutions, Gaussian input noise.
name: autoencoder
noise_std: 0.1         # in normalised-image units (0: a plain autoencoder, srl-zoo's "autoencoder")
corruption: null       # null or gaussian: the Gaussian noise above; occlusion: one rectangle per image set to 0 (srl-zoo's
                       # "dae": srl/priors/decoder.py, occlusion_boxes; noise_std unused)
occlusion_percentage: null   # with corruption=occlusion: the box's largest side as a fraction of the image (null: 0.5, srl-zoo's)
batch_size: 20         # frames per step (the paper: 20)
min_steps: 3000        # train at least this many optimizer steps: epochs = max(epochs, ceil(min_steps / steps an
                       # epoch)): the small datasets give few steps an epoch at 20 frames a step (why 3000:
                       # docs/results/2026-12-14-defaults-exploration.md).  0 turns it off; a shortened epoch
                       # (trainer.limit_train_batches) turns it off too.
pixel_weighting: false # true: error weighted per pixel by (its std over the training frames + 0.02),
                       # so that a small moving object counts (srl.methods.fixed.pixel_weights;
                       # docs/results/2026-12-14-session3-exploration.md says what it did).  Off by default.
