"""srl-evaluate on a finished run folder (and on a checkpoint inside it)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from hydra_utils import compose_train

from bench.browser import CHROMIUM, open_viewer
from srl.run.cli import evaluate_main
from srl.run.training import run


@pytest.fixture(scope="module")
def trained_run(synthetic_dir, tmp_path_factory):
    run_dir = tmp_path_factory.mktemp("evaluate") / "run"
    run(compose_train([f"dataset.dir={synthetic_dir}", "state_dim=2", "debug=fast", "evaluate_at_end=false"], run_dir))
    # srl-evaluate reads the Hydra config the CLI would have saved
    from omegaconf import OmegaConf

    (run_dir / ".hydra").mkdir()
    OmegaConf.save(compose_train([f"dataset.dir={synthetic_dir}", "state_dim=2", "debug=fast"], run_dir),
                   run_dir / ".hydra" / "config.yaml")
    return run_dir


def test_evaluate_run_folder_writes_metrics_and_figures(trained_run, capsys):
    assert not (trained_run / "plots" / "neighbours.png").exists()
    trained = json.loads((trained_run / "metrics.json").read_text())
    assert evaluate_main([str(trained_run)]) == 0
    m = json.loads((trained_run / "metrics.json").read_text())
    # a run folder is evaluated on the weights srl-train reported on (the final epoch, last.ckpt)
    assert m["val"]["knn_mse"] == pytest.approx(trained["val"]["knn_mse"], rel=1e-5)
    for split in ("val", "train", "all"):  # train: the split the paper's KNN-MSE script scored
        for key in ("knn_mse", "knn_mse_floor", "nieqa_local", "nieqa_global", "gt_corr_mean", "seq_cluster_ratio"):
            assert key in m[split]
    assert "linear_probe_r2" in m["val"]
    assert m["status"] == "ok" and m["config"]["method"] == "priors"  # the training record is kept
    for fig in ("state_space_val.png", "state_space_all.png", "neighbours.png"):
        assert (trained_run / "plots" / fig).stat().st_size > 1000
    assert "val KNN-MSE" in capsys.readouterr().out
    assert 20_000 < (trained_run / "viewer.html").stat().st_size < 2_000_000  # frames, arrays (and a decoder)


@pytest.mark.skipif(not Path(CHROMIUM).exists(), reason=f"{CHROMIUM} is absent: apt-get install -y chromium")
def test_evaluated_run_viewer_opens_in_chromium(trained_run, tmp_path):
    if not (trained_run / "viewer.html").exists():
        assert evaluate_main([str(trained_run), "--no-nieqa"]) == 0
    res = open_viewer(trained_run / "viewer.html", screenshot=tmp_path / "shot.png")
    assert res["state"] == "ready" and res["errors"] == [] and res["remote_requests"] == [], res
    assert res["frame_pixel"].endswith(",255")  # the hovered frame was drawn


def test_evaluate_checkpoint_to_other_folder(trained_run, tmp_path):
    ckpt = next((trained_run / "checkpoints").glob("best-*.ckpt"))
    assert evaluate_main([str(ckpt), "--no-nieqa", "--k", "3", "--no-viewer", "--out", str(tmp_path)]) == 0
    m = json.loads((tmp_path / "metrics.json").read_text())
    assert m["k"] == 3 and "nieqa_local" not in m["val"]
    assert (tmp_path / "states.npz").exists() and not (tmp_path / "viewer.html").exists()


def test_evaluate_missing_target_is_a_clear_error(tmp_path, capsys):
    with pytest.raises(SystemExit):
        evaluate_main([str(tmp_path / "nope")])
    assert "no such run folder or checkpoint" in capsys.readouterr().err
