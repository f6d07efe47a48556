"""Run folders and checkpoints written before srl/ moved into rooms (tests/fixtures/old_runs, main at 93f2cdb) still
load: in ``srl-evaluate`` (which also writes the viewer), as the RL job's frozen encoder (``obs=learned``, what the RL
table's reuse of representations loads) and as the priors module, whose hyper-parameters (prior weights, split,
reference point) are read back into the same settings."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pytest
import torch
import yaml

from srl.run.cli import evaluate_main
from srl.run.run_folder import read_run

FIXTURES = Path(__file__).resolve().parent / "fixtures" / "old_runs"
DATA_CHECKSUM = "3e9cfe76e49e0a21723373d8563f30921437136155a1d3ac178747dfe5036859"


def _copy(name: str, tmp_path: Path, tiny_button_dir: Path) -> Path:
    """The fixture run copied, pointed at this session's regenerated tiny_button dataset."""
    meta = json.loads((tiny_button_dir / "dataset.json").read_text())
    assert meta["checksums"]["data"] == DATA_CHECKSUM, "the tiny_button preset no longer makes the fixture's data"
    run = tmp_path / name
    shutil.copytree(FIXTURES / name, run)
    cfg_file = run / ".hydra" / "config.yaml"
    cfg = yaml.safe_load(cfg_file.read_text())
    cfg["data_root"] = str(tiny_button_dir.parent)
    cfg_file.write_text(yaml.safe_dump(cfg))
    metrics = json.loads((run / "metrics.json").read_text())
    metrics["config"]["dataset_dir"] = str(tiny_button_dir)
    (run / "metrics.json").write_text(json.dumps(metrics))
    return run


@pytest.mark.parametrize("name", ["priors5_inverse", "split_ae_inverse_reward"])
def test_old_run_evaluates_and_reproduces_its_states(name, tmp_path, tiny_button_dir):
    run = _copy(name, tmp_path, tiny_button_dir)
    old = np.load(FIXTURES / name / "states.npz")["states"]
    viewer = name == "priors5_inverse"  # the viewer once (it costs a few seconds)
    assert evaluate_main([str(run), "--no-nieqa", *([] if viewer else ["--no-viewer"])]) == 0
    new = np.load(run / "states.npz")["states"]
    np.testing.assert_allclose(new, old, rtol=0, atol=1e-5)
    metrics = json.loads((run / "metrics.json").read_text())
    assert metrics["status"] == "ok" and metrics["val"]["knn_mse"] > 0
    assert (run / "viewer.html").exists() == viewer


@pytest.mark.parametrize("name", ["priors5_inverse", "split_ae_inverse_reward"])
def test_old_checkpoint_loads_into_the_same_settings(name, tmp_path, tiny_button_dir):
    run = _copy(name, tmp_path, tiny_button_dir)
    module = read_run(run).load_module()
    settings = module.settings
    if name == "priors5_inverse":
        assert settings.enabled == ("temporal", "proportionality", "repeatability", "causality", "reference_point",
                                    "inverse")
        assert settings.weights["causality"] == 3.0 and module.ref_point.numel() == 3
        assert settings.pair_sets == ("same_action", "causality", "reference")
    else:
        assert settings.enabled == ("inverse", "reward", "reconstruction")
        assert settings.slices == {"reconstruction": (0, 1), "inverse": (1, 2), "reward": (2, 3)}
        assert settings.reconstruction_frames == 8 and settings.pair_sets == ()
    assert set(module.prior_heads) == {h for h in ("inverse", "reward", "reconstruction") if h in settings.enabled}


def test_old_run_is_an_rl_observation(tmp_path, tiny_button_dir):
    from srl.rl.encoders import load_learned, run_info

    run = _copy("priors5_inverse", tmp_path, tiny_button_dir)
    info = run_info(run)
    assert info["method"] == "priors" and info["priors"] == "five" and info["scene"] == "static_button_distractors"
    encoder = load_learned(run)
    frames = np.load(tiny_button_dir / "frames.npy")[:4]
    with torch.no_grad():
        got = encoder.encode(torch.from_numpy(frames)).numpy()
    np.testing.assert_allclose(got, np.load(FIXTURES / "priors5_inverse" / "states.npz")["states"][:4], atol=1e-4)
