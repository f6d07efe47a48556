"""Frozen-prefix cache (srl.backbones.feature_cache + EncoderModule hooks): same results as the uncached path, a clear
fallback over the memory budget, never fed the DAE's noisy training input."""

from __future__ import annotations

import lightning as L
import pytest
import torch

from srl.backbones import CNNEncoder, ResNetEncoder
from srl.backbones.feature_cache import FrozenPrefixCache, cache_key, decide
from srl.data.datamodule import SRLDataModule
from srl.methods.autoencoder import AutoencoderModule
from srl.methods.combined import PriorsModule
from srl.report.evaluation import encode_frames

WEIGHTS = {"temporal": 1.0, "proportionality": 1.0, "repeatability": 1.0, "causality": 1.0}


@pytest.mark.parametrize("freeze", [0, 3, 6, 8])
def test_resnet_prefix_then_rest_is_forward(freeze):
    torch.manual_seed(0)
    enc = ResNetEncoder(state_dim=3, freeze=freeze).eval()
    x = torch.randn(4, 3, 64, 64)
    with torch.no_grad():
        torch.testing.assert_close(enc.trainable_rest(enc.frozen_prefix(x)), enc(x), rtol=1e-5, atol=1e-6)


@pytest.mark.parametrize("freeze", [0, 2])
def test_cnn_prefix_then_rest_is_forward(freeze):
    torch.manual_seed(0)
    enc = CNNEncoder(state_dim=3, freeze=freeze).eval()
    x = torch.randn(4, 3, 64, 64)
    with torch.no_grad():
        torch.testing.assert_close(enc.trainable_rest(enc.frozen_prefix(x)), enc(x), rtol=1e-5, atol=1e-6)


def test_decide_modes_and_budget():
    enc = ResNetEncoder(state_dim=3, freeze=6)
    assert decide(enc, "auto", 1000, 32 * 1024, 1024)[0]
    assert not decide(enc, "off", 1000, 32 * 1024, 1024)[0]
    use, why = decide(enc, "auto", 100_000, 32 * 1024, 1024)  # 3125 MB > 1024 MB
    assert not use and "backbone.frozen_cache_mb" in why and "3125 MB" in why
    assert not decide(ResNetEncoder(state_dim=3, freeze=3), "auto", 1000, 1024, 1024)[0]  # too shallow
    assert decide(ResNetEncoder(state_dim=3, freeze=3), "on", 1000, 1024, 1024)[0]
    assert not decide(ResNetEncoder(state_dim=3, freeze=0), "on", 1000, 1024, 1024)[0]  # nothing frozen
    with pytest.raises(ValueError, match="backbone.frozen_cache"):
        decide(enc, "sometimes", 10, 10, 10)


def test_cache_build_matches_prefix():
    enc = ResNetEncoder(state_dim=3, freeze=6).eval()
    frames = torch.randint(0, 256, (10, 64, 64, 3), dtype=torch.uint8).numpy()
    prep = lambda f: f.float().movedim(-1, -3) / 255  # noqa: E731
    cache = FrozenPrefixCache.build(enc, frames, prep, batch_size=4)
    assert len(cache) == 10 and cache.features.shape[1:] == (128, 8, 8)
    with torch.no_grad():
        want = enc.frozen_prefix(prep(torch.from_numpy(frames[[7, 2]])))
    torch.testing.assert_close(cache.lookup(torch.tensor([7, 2])), want, rtol=1e-5, atol=1e-6)


def _fit(module, path, steps=3, precision="32-true"):
    L.seed_everything(0, verbose=False)
    dm = SRLDataModule(path=str(path), batch_size=16, groups_per_batch=2, seed=0)
    trainer = L.Trainer(max_steps=steps, limit_val_batches=0, logger=False, enable_checkpointing=False,
                        precision=precision,
                        enable_progress_bar=False, enable_model_summary=False, num_sanity_val_steps=0)
    trainer.fit(module, datamodule=dm)
    return trainer


@pytest.mark.parametrize(("channels_last", "precision"), [
    (True, "32-true"),
    # the default where bf16 is native (precision: auto); works on any CPU, but ~60 s where bf16 is emulated
    pytest.param(True, "bf16-mixed", marks=pytest.mark.slow),
    pytest.param(False, "32-true", marks=pytest.mark.slow),
])
def test_cached_training_equals_uncached(synthetic_dir, channels_last, precision):
    """Same seed, same batches: the weights after a few Adam steps agree within float tolerance (bf16: the cache
    holds the prefix's bf16 output, the same values the uncached path feeds the rest of the network)."""
    out, seen = {}, {}
    for mode in ("off", "on"):
        torch.manual_seed(0)
        m = PriorsModule(weights=WEIGHTS, backbone="resnet18", freeze=6, state_dim=2, channels_last=channels_last,
                         frozen_cache=mode)
        calls = []
        orig = m.encoder.frozen_prefix
        m.encoder.frozen_prefix = lambda x, orig=orig, calls=calls: (calls.append(len(x)), orig(x))[1]
        _fit(m, synthetic_dir, precision=precision)
        out[mode] = {k: v.detach().clone() for k, v in m.encoder.state_dict().items()}
        seen[mode] = calls
    # uncached: the prefix runs each step; cached: once over the whole dataset (6 x 30 frames), then never
    assert seen["off"] == []
    assert seen["on"] == [1, 180]  # one probe frame (the output size), then the build; none in the steps
    for k in out["off"]:
        torch.testing.assert_close(out["on"][k], out["off"][k], rtol=1e-4, atol=1e-5)
    # and training did move the trainable layers
    torch.manual_seed(0)
    init = PriorsModule(weights=WEIGHTS, backbone="resnet18", freeze=6, state_dim=2).encoder.state_dict()
    assert not torch.allclose(init["backbone.layer4.0.conv1.weight"], out["on"]["backbone.layer4.0.conv1.weight"])
    assert torch.equal(init["backbone.layer1.0.conv1.weight"], out["on"]["backbone.layer1.0.conv1.weight"])


class _FrameShapes(L.Callback):
    def __init__(self):
        self.shapes = []

    def on_train_batch_start(self, trainer, pl_module, batch, batch_idx):
        self.shapes.append(tuple(batch["frames"].shape))


@pytest.mark.parametrize(("weights", "mode", "fetched"), [
    (WEIGHTS, "on", False),  # the cache replaces the frames: the loader does not fetch them
    (WEIGHTS, "off", True),
    ({**WEIGHTS, "reconstruction": 1.0}, "on", True),  # the reconstruction reads the pixels: fetched
])
def test_training_fetches_frames_only_when_something_reads_them(synthetic_dir, weights, mode, fetched):
    m = PriorsModule(weights=weights, backbone="resnet18", freeze=7, state_dim=2, frozen_cache=mode, image_size=64)
    seen = _FrameShapes()
    dm = SRLDataModule(path=str(synthetic_dir), batch_size=16, groups_per_batch=2, seed=0)
    trainer = L.Trainer(max_steps=2, limit_val_batches=0, logger=False, enable_checkpointing=False,
                        enable_progress_bar=False, enable_model_summary=False, num_sanity_val_steps=0,
                        callbacks=[seen])
    trainer.fit(m, datamodule=dm)
    assert len(seen.shapes) == 2
    for shape in seen.shapes:  # [K distinct frames, H, W, 3] uint8, or the empty [K, 0] stand-in
        assert (shape[1:] == (64, 64, 3)) if fetched else (shape[1:] == (0,) and shape[0] > 0)
    assert dm.serve_frames  # reset after fit: a later loader serves frames again
    assert next(iter(dm.train_dataloader()))["frames"].shape[1:] == (64, 64, 3)


def test_cache_fallback_over_budget(synthetic_dir, capsys):
    m = PriorsModule(weights=WEIGHTS, backbone="resnet18", freeze=6, state_dim=2, frozen_cache="on",
                     frozen_cache_mb=0.5)
    _fit(m, synthetic_dir, steps=1)
    out = capsys.readouterr().out
    assert "frozen-prefix cache: off" in out and "backbone.frozen_cache_mb=0.5" in out


def test_cache_on_reports_and_serves_the_final_states(synthetic_dir, capsys):
    m = PriorsModule(weights=WEIGHTS, backbone="resnet18", freeze=7, state_dim=2, frozen_cache="auto")
    trainer = _fit(m, synthetic_dir, steps=1)
    assert "frozen-prefix cache: on (180 frames" in capsys.readouterr().out
    assert m.feature_cache is not None  # kept after fit: the final states of every frame read it
    dm = trainer.datamodule
    calls = []
    orig = m.encoder.frozen_prefix
    m.encoder.frozen_prefix = lambda x: (calls.append(len(x)), orig(x))[1]
    cached = encode_frames(m, dm)
    assert calls == [] and cached.shape == (180, 2)
    m.feature_cache = None
    torch.testing.assert_close(torch.from_numpy(encode_frames(m, dm)), torch.from_numpy(cached), rtol=1e-4, atol=1e-5)


def test_cache_key_names_what_the_outputs_depend_on():
    torch.manual_seed(0)
    enc = ResNetEncoder(state_dim=3, freeze=6)
    k = cache_key(enc, "abc", "normalize=simple")
    assert k == cache_key(enc, "abc", "normalize=simple")
    assert k != cache_key(enc, "abd", "normalize=simple")  # other frames
    assert k != cache_key(enc, "abc", "normalize=imagenet")  # other input preparation
    # a trainable (not frozen) weight does not change it; a frozen one does
    with torch.no_grad():
        enc.backbone.layer4[0].conv1.weight.add_(1.0)
    assert k == cache_key(enc, "abc", "normalize=simple")
    with torch.no_grad():
        enc.backbone.conv1.weight[0, 0, 0, 0] += 1e-3
    assert k != cache_key(enc, "abc", "normalize=simple")
    shallower, deeper = ResNetEncoder(state_dim=3, freeze=5), ResNetEncoder(state_dim=3, freeze=6)
    assert cache_key(shallower, "abc", "s") != cache_key(deeper, "abc", "s")


def test_cache_on_disk_is_shared_by_jobs(synthetic_dir, tmp_path, capsys):
    """Two jobs with the same frozen weights and frames: the first writes the cache, the second reads it (and
    never runs the prefix); other frozen weights give another file."""
    store = tmp_path / "prefix_cache"
    states = []
    for seed in (0, 0, 1):
        torch.manual_seed(seed)
        m = PriorsModule(weights=WEIGHTS, backbone="resnet18", freeze=7, state_dim=2, frozen_cache="on",
                         frozen_cache_dir=str(store))
        calls = []
        orig = m.encoder.frozen_prefix
        m.encoder.frozen_prefix = lambda x, orig=orig, calls=calls: (calls.append(len(x)), orig(x))[1]
        _fit(m, synthetic_dir, steps=1)
        states.append((m.feature_cache.features.clone(), calls, capsys.readouterr().out))
    (f0, c0, o0), (f1, c1, o1), (f2, c2, o2) = states
    assert "written to" in o0 and c0 == [1, 180]
    assert "read from" in o1 and c1 == [1]  # the probe frame only
    assert torch.equal(f0, f1)
    assert "written to" in o2 and not torch.equal(f0, f2)  # seed 1: other random frozen weights
    assert len(list(store.glob("*.pt"))) == 2 and not list(store.glob(".*tmp*"))
    # a damaged file is rebuilt, not trusted
    victim = sorted(store.glob("*.pt"))[0]
    victim.write_bytes(b"not a tensor")
    cache, loaded = FrozenPrefixCache.load_or_build(victim, ResNetEncoder(state_dim=2, freeze=7).eval(),
                                                    torch.zeros((4, 64, 64, 3), dtype=torch.uint8).numpy(),
                                                    lambda f: f.float().movedim(-1, -3))
    assert not loaded and len(cache) == 4 and torch.load(victim).shape[0] == 4


def test_autoencoder_trains_uncached_and_reads_the_cache_for_clean_states(synthetic_dir, capsys):
    """The DAE's noisy training input goes through the whole encoder whether the cache is on or off (same
    weights after the steps); with it on, the clean-frame states (final and validation) read the cache."""
    out, states = {}, {}
    for mode in ("off", "on"):
        torch.manual_seed(0)
        m = AutoencoderModule(backbone="resnet18", freeze=7, state_dim=2, frozen_cache=mode, noise_std=0.1)
        L.seed_everything(0, verbose=False)
        dm = SRLDataModule(path=str(synthetic_dir), mode="frames", batch_size=16, seed=0)
        trainer = L.Trainer(max_steps=2, limit_val_batches=0, logger=False, enable_checkpointing=False,
                            enable_progress_bar=False, enable_model_summary=False, num_sanity_val_steps=0)
        trainer.fit(m, datamodule=dm)
        out[mode] = {k: v.detach().clone() for k, v in m.state_dict().items()}
        calls = []
        m.encoder.trainable_rest = (lambda h, orig=m.encoder.trainable_rest, calls=calls:
                                    (calls.append(len(h)), orig(h))[1])
        states[mode] = (torch.from_numpy(encode_frames(m, dm)), calls)
    assert "frozen-prefix cache: on (180 frames" in capsys.readouterr().out
    for k in out["off"]:
        torch.testing.assert_close(out["on"][k], out["off"][k], rtol=1e-4, atol=1e-5)
    (s_off, c_off), (s_on, c_on) = states["off"], states["on"]
    assert c_off == [] and sum(c_on) == 180  # cached: every frame's state from the stored prefix outputs
    torch.testing.assert_close(s_on, s_off, rtol=1e-4, atol=1e-5)


def test_jobs_starting_at_once_build_the_cache_once(tmp_path, monkeypatch, capsys):
    """While another job holds the build lock, load_or_build waits, then reads that job's file instead of building."""
    import fcntl
    import threading
    import time

    path = tmp_path / "prefix.pt"
    builds = []
    monkeypatch.setattr(FrozenPrefixCache, "build",
                        classmethod(lambda cls, *a, **k: (builds.append(1), cls(torch.zeros(4, 2)))[1]))
    frames = torch.zeros((4, 8, 8, 3), dtype=torch.uint8).numpy()
    other = open(tmp_path / ".prefix.pt.lock", "a")  # the other job, building
    fcntl.flock(other, fcntl.LOCK_EX)
    got = {}
    t = threading.Thread(target=lambda: got.update(r=FrozenPrefixCache.load_or_build(path, None, frames, None)))
    t.start()
    time.sleep(0.5)
    assert t.is_alive()  # waiting for the lock
    torch.save(torch.ones(4, 2), path)  # the other job's result
    fcntl.flock(other, fcntl.LOCK_UN)
    other.close()
    t.join(10)
    cache, loaded = got["r"]
    assert loaded and builds == [] and torch.equal(cache.features, torch.ones(4, 2))
    assert "another job is building" in capsys.readouterr().err
    # no other job: built once, written, then read by the next
    path.unlink()
    assert FrozenPrefixCache.load_or_build(path, None, frames, None)[1] is False and builds == [1]
    assert FrozenPrefixCache.load_or_build(path, None, frames, None)[1] is True and builds == [1]


def test_channels_last_keeps_the_cached_maps_in_that_layout_and_adam_is_fused(synthetic_dir):
    """With channels_last the in-memory cache is stored channels_last (a step's rows are gathered in the layout the
    trainable rest runs in, no conversion a step); the optimiser uses Adam's fused kernel on the CPU."""
    from srl.methods.encoder import adam_kernel

    torch.manual_seed(0)
    m = PriorsModule(weights=WEIGHTS, backbone="resnet18", freeze=7, state_dim=2, frozen_cache="on",
                     channels_last=True)
    trainer = _fit(m, synthetic_dir, steps=1)
    f = m.feature_cache.features
    assert f.ndim == 4 and f.is_contiguous(memory_format=torch.channels_last)
    h = m.feature_cache.lookup(torch.tensor([0, 5, 7]), channels_last=True)
    assert h.is_contiguous(memory_format=torch.channels_last)
    assert trainer.optimizers[0].defaults["fused"] is True
    assert adam_kernel([torch.zeros(3, requires_grad=True)]) == {"fused": True}
    assert adam_kernel([]) == {}
