# Variational autoencoder (srl-zoo's "vae"): the encoder gives the mean and log-variance of a Gaussian over the
# state, a sample is decoded by the autoencoder's decoder (5 transposed convolutions); loss = squared error summed
# over the image + beta * KL(N(mu, sigma^2) || N(0, I)), per image. The state is the mean. srl/methods/vae.py
name: vae
beta: 1.0              # > 1: the beta-VAE (Higgins et al. 2017)
batch_size: 20         # frames per step, as method=autoencoder
min_steps: 3000        # as method=autoencoder (conf/method/autoencoder.yaml): at least this many optimizer steps
reconstruction_weight: null   # weight of the reconstruction term against beta * KL (null: 1; srl-zoo's: 0.5e-6)
reduction: null        # null or mean: both terms averaged over the batch's frames; sum: summed over them (srl-zoo's)
perceptual_dae: null   # DARLA (srl-zoo's "perceptual similarity"): a method=autoencoder run folder or checkpoint; the
                       # reconstruction term becomes the squared distance of that frozen DAE's encodings of the frame and
                       # of the reconstruction (srl/priors/model_losses.py, perceptual_vae_loss)
perceptual_weight: null  # with perceptual_dae: the weight of that term against beta * KL (null: 1; srl-zoo's: 1e-6)
