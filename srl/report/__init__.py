"""The report room: what a run shows once its states exist.

- :mod:`srl.report.evaluation`: the end-of-run evaluation (every metric on the validation, training and all frames,
  ``states.npz``, the figures, ``viewer.html``);
- :mod:`srl.report.callbacks`: the per-epoch KNN-MSE (and state-space plot) callback;
- :mod:`srl.report.plots`: the figures; :mod:`srl.report.loggers`: TensorBoard's HParams and figure logging;
- :mod:`srl.report.viewer` (with ``viewer.js``, its own canvas renderer, and ``viewer_page.html``): the
  interactive state-space page; :mod:`srl.report.decoder_export`: a run's decoder in int8 for the
  page's latent traversal.

Rules: Lightning callbacks and loggers, matplotlib, PIL; no Hydra or OmegaConf (nothing here reads the config);
of ``srl``: the metrics, the methods' modules it evaluates, the backbones' preprocessing.
"""
