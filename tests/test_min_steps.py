"""``method.min_steps``: the autoencoder trains at least that many optimizer steps (srl.run.build.resolve_epochs)."""

from __future__ import annotations

import csv

from hydra_utils import compose_train

from srl.run.build import resolve_epochs
from srl.run.training import run


def test_resolve_epochs():
    assert resolve_epochs(15, 3000, 39) == 77          # dataset 1: 585 steps in 15 epochs -> 77 epochs
    assert resolve_epochs(15, 3000, 189) == 16         # dataset 2
    assert resolve_epochs(15, 3000, 210) == 15         # dataset 3: already 3150 steps
    assert resolve_epochs(15, 3000, 200) == 15         # exactly 3000
    assert resolve_epochs(15, 0, 43) == 15 and resolve_epochs(15, None, 43) == 15
    assert resolve_epochs(15, 3000, 43, limited=True) == 15  # a shortened epoch keeps the epochs asked for


def test_autoencoder_trains_min_steps(tiny_button_dir, tmp_path):
    cfg = compose_train(["method=autoencoder", "dataset=tiny_button", f"dataset.dir={tiny_button_dir}", "epochs=1",
                         "method.min_steps=7", "nieqa=false", "evaluate_at_end=false",
                         "trainer.enable_progress_bar=false"], tmp_path)
    m = run(cfg)
    rows = list(csv.DictReader(open(tmp_path / "csv" / "metrics.csv")))
    epochs = {int(r["epoch"]) for r in rows if r.get("val/knn_mse")}  # KNN-MSE every epoch
    steps = max(int(r["step"]) for r in rows) + 1
    assert m["config"]["epochs"] == len(epochs) > 1  # raised from 1
    assert steps >= 7
    assert m["config"]["min_steps"] == 7
