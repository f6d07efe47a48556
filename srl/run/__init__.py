"""The run room: one training job from a composed config to its run folder.

- :mod:`srl.run.config`: the checks of a composed config, before any work (each message names the key);
- :mod:`srl.run.build`: the builders every entry point shares (dataset folder, DataModule, module, loggers,
  callbacks, checkpoint lookup);
- :mod:`srl.run.training`: one training job, ``run(cfg)``: train, evaluate, write ``metrics.json``;
- :mod:`srl.run.run_folder`: the one reader of a run folder (config, metrics, dataset, checkpoint);
- :mod:`srl.run.checkpoint_io`: checkpoints written to a temporary name and renamed;
- :mod:`srl.run.run_viewer`: ``viewer.html`` on demand for a run folder, ``viewers.html`` for a sweep folder;
- :mod:`srl.run.cli`: the entry points ``srl-train``, ``srl-evaluate`` and ``srl-viewer`` (nothing imports it).

Rules: the only room that reads Hydra's config machinery besides the methods' builders; it may import every other
room of ``srl`` except the RL one (:mod:`srl.rl` builds on it, not the other way round).
"""
