"""The metrics room: how good a state is, as pure functions of arrays.

- :mod:`srl.metrics.scores`: KNN-MSE and its ground-truth floor, ground-truth correlation, the linear probe, the
  sequence-clustering index, and :func:`~srl.metrics.scores.all_metrics`;
- :mod:`srl.metrics.nieqa`: NIEQA (Zhang, Ren & Zhang 2012), our vectorised formulation;
- :mod:`srl.metrics.neighbours`: the exact neighbour search the others share;
- :mod:`srl.metrics.reference_offset`: the per-sequence offset of the states at a reference point.

Rules: numpy, scipy, scikit-learn; no torch training code, no Lightning, Hydra or OmegaConf; nothing of ``srl``
outside this folder.
"""
