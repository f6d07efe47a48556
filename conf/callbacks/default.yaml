knn_every_n_epochs: 1       # validation KNN-MSE (val/knn_mse) each epoch; the GT floor is logged once
plot: end                   # state-space plot: "epoch" (every epoch), "end" or "none"
checkpoint_monitor: val/knn_mse   # what checkpoints/best-*.ckpt is selected on (uses the ground truth)
evaluate: last              # the weights the end-of-run metrics use: "last" (final epoch, no ground truth
                            # involved) or "best" (the checkpoint_monitor's best: optimistic)
early_stopping_patience: null
viewer: true                # viewer.html in the run folder: interactive state space + frames + latent traversal
                            # (srl/report/viewer.py; docs/viewer.md); false: write it later with srl-viewer <run>
