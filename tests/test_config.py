"""Every option of every config group composes and instantiates; bad values fail before any work with a
message naming the key."""

from __future__ import annotations

import pytest
from hydra_utils import compose_train, group_options
from omegaconf import OmegaConf

from srl.data.datamodule import SRLDataModule
from srl.run.build import build_datamodule, build_module
from srl.run.config import ConfigError, check_config

GROUPS = ["dataset", "priors", "backbone", "method", "trainer", "logger", "callbacks", "profile", "experiment",
          "debug"]


@pytest.mark.parametrize("group,option", [(g, o) for g in GROUPS for o in group_options(g)])
def test_every_option_composes(group, option, tmp_path):
    cfg = compose_train([f"{group}={option}"], tmp_path)
    OmegaConf.to_container(cfg, resolve=True)  # every interpolation resolves
    if not (group == "backbone" and option == "resnet18_imagenet") and not (group == "profile" and option == "paper"):
        check_config(cfg)


def test_generate_config_composes_for_every_dataset():
    for option in group_options("dataset"):
        cfg = compose_train([f"dataset={option}"], name="generate")
        c = OmegaConf.to_container(cfg, resolve=True)
        assert c["episodes"] >= 1 and c["steps"] >= 2 and c["dataset"]["dir"].endswith(f"-{c['image_size']}px")


def test_profiles():
    paper = compose_train(["profile=paper"])
    assert (paper.image_size, paper.batch_size, paper.lr, paper.lr_decay, paper.epochs) == (224, 10, 1e-4, 3e-6, 15)
    assert paper.backbone.name == "resnet18" and paper.backbone.pretrained is True and paper.backbone.freeze == 3
    assert compose_train(["profile=paper", "backbone=cnn"]).backbone.name == "cnn"  # the command line wins
    cpu = compose_train([])
    assert cpu.image_size == 64 and cpu.backbone.name == "cnn"
    assert compose_train(["priors=four"]).priors.weights.reference_point == 0


@pytest.mark.parametrize("method", group_options("method"))
@pytest.mark.parametrize("backbone", ["cnn", "resnet18"])
def test_every_method_and_backbone_instantiates(method, backbone, synthetic_dir, tmp_path):
    cfg = compose_train([f"method={method}", f"backbone={backbone}", f"dataset.dir={synthetic_dir}", "state_dim=2",
                         "dataset.reference=button"], tmp_path)
    check_config(cfg, synthetic_dir)
    dm = build_datamodule(cfg, synthetic_dir)
    assert isinstance(dm, SRLDataModule)
    dm.setup("fit")
    if method != "ground_truth":
        module = build_module(cfg, dm)
        batch = next(iter(dm.val_dataloader()))
        dim = 16 * 16 * 3 if method == "pixels" else 2  # pixels: the 16 px image is the state
        assert module.encode(batch["frames"]).shape == (len(batch["frames"]), dim)


@pytest.mark.parametrize("override,key", [
    (["priors.weights.temporal=-1"], "priors.weights.temporal"),
    (["+priors.weights.slowness=1"], "priors.weights.slowness"),
    (["backbone=resnet18", "backbone.freeze=9"], "backbone.freeze"),
    (["backbone.freeze=6"], "backbone.freeze"),
    (["state_dim=0"], "state_dim"),
    (["method.name=nope"], "method.name"),
    (["dataset.action_match=fuzzy"], "dataset.action_match"),
    (["image_size=50"], "image_size"),
    (["callbacks.evaluate=middle"], "callbacks.evaluate"),
    (["callbacks.viewer=maybe"], "callbacks.viewer"),
    (["priors.weights.temporal=0", "priors.weights.proportionality=0", "priors.weights.repeatability=0",
      "priors.weights.causality=0", "priors.weights.reference_point=0"], "priors.weights"),
])
def test_bad_values_name_the_key(override, key):
    cfg = compose_train(override)
    with pytest.raises(ConfigError) as err:
        check_config(cfg)
    assert str(err.value).startswith(f"{key}:")


def test_missing_dataset_names_the_generate_command(tmp_path):
    cfg = compose_train(["dataset=complex_3d", f"data_root={tmp_path}"])
    with pytest.raises(ConfigError) as err:
        check_config(cfg, tmp_path / "complex_3d-64px")
    msg = str(err.value)
    assert msg.startswith("dataset.dir:") and "srl-generate dataset=complex_3d image_size=64" in msg
