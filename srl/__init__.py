"""srl-priors: state representation learning with robotic priors, one room per idea (docs/architecture.md).

- :mod:`srl.priors`: the priors and srl-zoo's losses, their registry, the pair sets, the priors config;
- :mod:`srl.backbones`: the encoders, their registry, pretrained weights, the frozen-prefix cache;
- :mod:`srl.data`: the dataset folder served to Lightning (DataModule, batch sampler);
- :mod:`srl.methods`: the methods (Lightning systems and representations with no training) and their registry;
- :mod:`srl.metrics`: KNN-MSE, NIEQA, probes, sequence clustering, reference offset;
- :mod:`srl.report`: evaluation of a run, figures, loggers, callbacks, the viewer;
- :mod:`srl.run`: config checks, builders, one training job, the run-folder reader, ``srl-train``/``srl-evaluate``;
- :mod:`srl.rl`: PPO on frozen representations, ``srl-rl``;
- :mod:`srl.errors`: the user's errors (one line, exit 2), and :mod:`srl.files`: result files written whole or not
  at all (a failed write in one line); both shared by every room.
"""
