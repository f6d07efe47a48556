"""logger=tensorboard: a real short training run, its event files read back with TensorBoard's own reader
(scalars of every epoch, images, the config as hyper-parameters with a real final metric)."""

from __future__ import annotations

import math

import pytest
from hydra_utils import compose_train
from tensorboard.backend.event_processing.event_accumulator import EventAccumulator
from tensorboard.plugins.hparams import plugin_data_pb2

from srl.run.build import build_loggers
from srl.run.training import run

EPOCHS = 3


def _accumulator(run_dir):
    tb = run_dir / "tensorboard"
    assert list(tb.glob("events.out.tfevents.*")), sorted(p.name for p in run_dir.iterdir())
    ea = EventAccumulator(str(tb), size_guidance={"images": 0, "scalars": 0, "tensors": 0})
    ea.Reload()
    return ea


def _hparams(ea) -> tuple[dict, list[str]]:
    """(hyper-parameters of the session, metric tags of the experiment) from the hparams plugin's summaries."""
    content = ea.PluginTagToContent("hparams")
    hp, metrics = {}, []
    for raw in content.values():
        data = plugin_data_pb2.HParamsPluginData.FromString(raw)
        if data.HasField("session_start_info"):
            for k, v in data.session_start_info.hparams.items():
                hp[k] = v.WhichOneof("kind") and getattr(v, v.WhichOneof("kind"))
        if data.HasField("experiment"):
            metrics += [m.name.tag for m in data.experiment.metric_infos]
    return hp, metrics


def test_tensorboard_run_reads_back(tiny_button_dir, tmp_path):
    cfg = compose_train(["logger=tensorboard", "dataset=tiny_button", f"dataset.dir={tiny_button_dir}",
                         "debug=fast", f"epochs={EPOCHS}", "callbacks.plot=epoch", "nieqa=false", "seed=101"],
                        tmp_path)
    metrics = run(cfg)
    ea = _accumulator(tmp_path)
    tags = ea.Tags()

    # the scalars that come through Lightning: val/knn_mse once per epoch, in epoch order
    knn = ea.Scalars("val/knn_mse")
    assert len(knn) == EPOCHS
    assert [e.step for e in knn] == sorted(e.step for e in knn) and len({e.step for e in knn}) == EPOCHS
    assert all(math.isfinite(e.value) and e.value > 0 for e in knn)
    epochs = sorted({int(e.value) for e in ea.Scalars("epoch")})
    assert epochs == list(range(EPOCHS))
    assert "train/loss" in tags["scalars"]

    # the images, each time they were drawn: the per-epoch state space and the end-of-run figures
    assert len(ea.Images("val/state_space")) == EPOCHS
    for key in ("eval/state_space_val", "eval/state_space_all", "eval/neighbours"):
        (img,) = ea.Images(key)
        assert img.width > 100 and img.height > 100 and img.encoded_image_string[:4] == b"\x89PNG"
    assert ea.Images("eval/neighbours")[0].step >= knn[-1].step

    # hyper-parameters: the flattened config, and the final metric with its real value
    hp, hp_metrics = _hparams(ea)
    assert hp["method/name"] == "priors" and hp["dataset/name"] == "tiny_button"
    assert hp["seed"] == 101 and hp["epochs"] == EPOCHS
    assert "eval/val/knn_mse_ratio" in hp_metrics and "eval/val/knn_mse" in hp_metrics
    (final,) = ea.Scalars("eval/val/knn_mse_ratio")
    assert final.value == pytest.approx(metrics["val"]["knn_mse_ratio"], rel=1e-5)
    assert ea.Scalars("eval/all/knn_mse")[0].value == pytest.approx(metrics["all"]["knn_mse"], rel=1e-5)


@pytest.mark.parametrize("logger,expected", [("csv", ["CSVLogger"]),
                                             ("tensorboard", ["CSVLogger", "RunTensorBoardLogger"]),
                                             ("wandb", ["CSVLogger", "WandbLogger"]),
                                             ("both", ["CSVLogger", "WandbLogger", "RunTensorBoardLogger"])])
def test_logger_groups(logger, expected, tmp_path):
    cfg = compose_train([f"logger={logger}"], tmp_path)
    loggers = build_loggers(cfg, tmp_path, resumed=False)
    assert [type(lg).__name__ for lg in loggers] == expected
    if "RunTensorBoardLogger" in expected:
        assert loggers[-1].log_dir == str(tmp_path / "tensorboard") and loggers[-1].run_params["seed"] == 0
