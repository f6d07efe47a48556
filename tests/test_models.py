"""Tests for srl/backbones/ (fast: small inputs, 1-2 threads)."""

from __future__ import annotations

import urllib.error

import pytest
import torch
from torch import nn

from srl.backbones import (
    IMAGENET_MEAN,
    IMAGENET_STD,
    RESNET_CHILDREN,
    CNNEncoder,
    ResNetEncoder,
    build_encoder,
    preprocess,
)
from srl.priors.decoder import ConvDecoder, DenoisingAutoencoder

torch.set_num_threads(2)

RESNET_FILE = "resnet18-f37072fd.pth"


def _expected_resnet_trainable(model: ResNetEncoder, freeze: int) -> list[str]:
    names = []
    for child in RESNET_CHILDREN[freeze:]:
        names += [f"backbone.{child}.{n}" for n, _ in getattr(model.backbone, child).named_parameters()]
    names += [f"head.{n}" for n, _ in model.head.named_parameters()]
    return sorted(names)


def _resnet18_state_dict(seed: int = 0) -> dict[str, torch.Tensor]:
    """A full torchvision resnet18 state dict (fc included) with known random weights."""
    from torchvision.models import resnet18

    torch.manual_seed(seed)
    net = resnet18(weights=None)
    with torch.no_grad():
        for p in net.parameters():
            p.normal_()
        for b in net.buffers():
            if b.dtype.is_floating_point:
                b.uniform_(0.5, 1.5)
    return net.state_dict()


# ---------------------------------------------------------------- shapes
@torch.no_grad()
def test_resnet_output_shape():
    m = ResNetEncoder(state_dim=5, freeze=0).eval()
    assert m(torch.randn(2, 3, 32, 32)).shape == (2, 5)
    assert m(torch.randn(1, 3, 64, 48)).shape == (1, 5)
    assert m.features(torch.randn(2, 3, 32, 32)).shape == (2, 512)
    assert isinstance(m.backbone.fc, nn.Identity)


@torch.no_grad()
@pytest.mark.parametrize("size", [64, 224])
def test_cnn_output_shape(size):
    m = CNNEncoder(state_dim=3)
    assert m(torch.randn(2, 3, size, size)).shape == (2, 3)
    assert len(m.blocks) == 5


def test_cnn_options():
    m = CNNEncoder(state_dim=2, channels=(8, 16, 16), hidden=32, strides=(2, 2, 1), pool_size=1)
    assert m(torch.randn(3, 3, 32, 32)).shape == (3, 2)
    with pytest.raises(ValueError, match="strides"):
        CNNEncoder(channels=(8, 16), strides=(2, 2, 2))


@torch.no_grad()
@pytest.mark.parametrize("size", [64, 224])
def test_decoder_exact_size(size):
    d = ConvDecoder(state_dim=3, image_size=size)
    out = d(torch.randn(2, 3))
    assert out.shape == (2, 3, size, size)
    n_deconv = sum(isinstance(m, nn.ConvTranspose2d) for m in d.modules())
    assert n_deconv == 5


def test_decoder_bad_size_and_tanh():
    with pytest.raises(ValueError, match="multiple of 32"):
        ConvDecoder(image_size=100)
    d = ConvDecoder(image_size=32, output_activation="tanh")
    out = d(torch.randn(4, 3) * 100)
    assert out.abs().max() <= 1.0


# ---------------------------------------------------------------- freezing
@pytest.mark.parametrize("freeze", [0, 3, 5, 8])
def test_resnet_freeze_trainable_params(freeze):
    m = ResNetEncoder(state_dim=3, freeze=freeze)
    trainable = sorted(n for n, p in m.named_parameters() if p.requires_grad)
    assert trainable == _expected_resnet_trainable(m, freeze)
    assert sorted(m.trainable_parameter_names()) == trainable
    frozen = [n for n, p in m.named_parameters() if not p.requires_grad]
    for n in frozen:
        assert n.split(".")[1] in RESNET_CHILDREN[:freeze]


@pytest.mark.parametrize("freeze", [-1, 9])
def test_resnet_freeze_out_of_range(freeze):
    with pytest.raises(ValueError, match=r"backbone\.freeze.*0\.\.8"):
        ResNetEncoder(freeze=freeze)


@pytest.mark.parametrize("freeze", [-1, 6])
def test_cnn_freeze_out_of_range(freeze):
    with pytest.raises(ValueError, match=r"backbone\.freeze.*0\.\.5"):
        CNNEncoder(freeze=freeze)


def test_resnet_frozen_bn_stays_eval_and_stats_fixed():
    m = ResNetEncoder(state_dim=3, freeze=5)  # conv1, bn1, relu, maxpool, layer1 frozen
    m.train()
    assert m.training
    assert not m.backbone.bn1.training
    assert not m.backbone.layer1[0].bn1.training
    assert m.backbone.layer2[0].bn1.training
    frozen_bns = [m.backbone.bn1, m.backbone.layer1[1].bn2]
    free_bn = m.backbone.layer2[0].bn1
    before = [bn.running_mean.clone() for bn in frozen_bns]
    free_before = free_bn.running_mean.clone()
    m(torch.randn(4, 3, 32, 32) * 3 + 1)
    for bn, b in zip(frozen_bns, before, strict=True):
        assert torch.equal(bn.running_mean, b)
    assert not torch.equal(free_bn.running_mean, free_before)
    # eval() then train() again keeps the frozen part in eval
    m.eval()
    assert not m.backbone.layer2[0].bn1.training
    m.train()
    assert not m.backbone.bn1.training and m.backbone.layer2[0].bn1.training


def test_resnet_freeze0_all_bn_train():
    m = ResNetEncoder(freeze=0).train()
    assert all(mod.training for mod in m.modules())


def test_cnn_freeze_semantics():
    m = CNNEncoder(state_dim=3, freeze=2).train()
    trainable = {
        n.split(".")[1] for n, p in m.named_parameters() if p.requires_grad and n.startswith("blocks")
    }
    assert trainable == {"2", "3", "4"}
    assert not m.blocks[1][1].training and m.blocks[2][1].training
    frozen_bn, free_bn = m.blocks[0][1], m.blocks[3][1]
    b0, b1 = frozen_bn.running_mean.clone(), free_bn.running_mean.clone()
    m(torch.randn(4, 3, 32, 32) + 1)
    assert torch.equal(frozen_bn.running_mean, b0)
    assert not torch.equal(free_bn.running_mean, b1)


def test_gradients_flow_to_trainable_only():
    m = ResNetEncoder(state_dim=3, freeze=5).train()
    m(torch.randn(2, 3, 32, 32)).sum().backward()
    for n, p in m.named_parameters():
        if p.requires_grad:
            assert p.grad is not None and p.grad.abs().sum() > 0, n
        else:
            assert p.grad is None, n


# ---------------------------------------------------------------- pretrained weights
def test_pretrained_from_local_file(tmp_path):
    sd = _resnet18_state_dict(seed=1)
    path = tmp_path / "weights.pth"
    torch.save({k: v for k, v in sd.items() if not k.startswith("fc.")}, path)
    m = ResNetEncoder(state_dim=3, freeze=3, pretrained=str(path))
    loaded = m.backbone.state_dict()
    for k, v in loaded.items():
        assert torch.equal(v, sd[k]), k
    # freezing still applied after loading
    assert not m.backbone.conv1.weight.requires_grad and m.backbone.layer1[0].conv1.weight.requires_grad


def test_pretrained_file_with_fc_keys(tmp_path):
    sd = _resnet18_state_dict(seed=2)
    assert "fc.weight" in sd
    path = tmp_path / RESNET_FILE
    torch.save(sd, path)
    m = ResNetEncoder(pretrained=path)  # a Path works too
    assert torch.equal(m.backbone.layer4[1].conv2.weight, sd["layer4.1.conv2.weight"])
    assert torch.equal(m.backbone.bn1.running_var, sd["bn1.running_var"])


def test_pretrained_file_missing_key(tmp_path):
    sd = _resnet18_state_dict()
    del sd["layer3.0.bn1.weight"]
    path = tmp_path / "broken.pth"
    torch.save(sd, path)
    with pytest.raises(RuntimeError, match=r"broken\.pth.*layer3\.0\.bn1\.weight"):
        ResNetEncoder(pretrained=str(path))


def test_pretrained_file_unexpected_key(tmp_path):
    sd = _resnet18_state_dict()
    sd["extra.weight"] = torch.zeros(1)
    path = tmp_path / "extra.pth"
    torch.save(sd, path)
    with pytest.raises(RuntimeError, match=r"extra\.pth.*extra\.weight"):
        ResNetEncoder(pretrained=str(path))


def test_pretrained_missing_file(tmp_path):
    path = tmp_path / "nope.pth"
    with pytest.raises(FileNotFoundError, match=r"nope\.pth"):
        ResNetEncoder(pretrained=str(path))


def _fail_download(*args, **kwargs):
    raise urllib.error.URLError("network unreachable (test)")


def test_pretrained_true_offline_clear_error(tmp_path, monkeypatch):
    monkeypatch.setenv("TORCH_HOME", str(tmp_path))
    monkeypatch.setattr(torch.hub, "download_url_to_file", _fail_download)
    with pytest.raises(RuntimeError) as info:
        ResNetEncoder(pretrained=True)
    msg = str(info.value)
    expected_cache = str(tmp_path / "hub" / "checkpoints" / RESNET_FILE)
    assert expected_cache in msg
    assert f"backbone.pretrained=/path/to/{RESNET_FILE}" in msg


def test_pretrained_true_uses_hub_cache(tmp_path, monkeypatch):
    monkeypatch.setenv("TORCH_HOME", str(tmp_path))
    monkeypatch.setattr(torch.hub, "download_url_to_file", _fail_download)
    sd = _resnet18_state_dict(seed=3)
    ckpt_dir = tmp_path / "hub" / "checkpoints"
    ckpt_dir.mkdir(parents=True)
    torch.save(sd, ckpt_dir / RESNET_FILE)
    m = ResNetEncoder(pretrained=True)
    assert torch.equal(m.backbone.conv1.weight, sd["conv1.weight"])


# ---------------------------------------------------------------- DAE
def test_dae_noise_only_in_train():
    enc = CNNEncoder(state_dim=3, channels=(8, 8, 8, 8, 8), hidden=16)
    dec = ConvDecoder(state_dim=3, image_size=32, channels=(8, 8, 8, 8, 8))
    dae = DenoisingAutoencoder(enc, dec, noise_std=0.5)
    seen = []
    enc.register_forward_pre_hook(lambda mod, args: seen.append(args[0].detach().clone()))
    x = torch.zeros(4, 3, 32, 32)
    dae.eval()
    z, recon = dae(x)
    assert z.shape == (4, 3) and recon.shape == x.shape
    assert torch.equal(seen[-1], x)
    dae.train()
    z, recon = dae(x)
    noise = seen[-1] - x
    assert 0.4 < noise.std().item() < 0.6
    assert recon.shape == x.shape
    dae_nonoise = DenoisingAutoencoder(enc, dec, noise_std=0.0).train()
    dae_nonoise(x)
    assert torch.equal(seen[-1], x)


def test_dae_size_mismatch():
    dae = DenoisingAutoencoder(CNNEncoder(), ConvDecoder(image_size=64))
    with pytest.raises(ValueError, match="image_size"):
        dae.eval()(torch.zeros(1, 3, 32, 32))


# ---------------------------------------------------------------- preprocess
def test_preprocess_simple_and_layout():
    frames = torch.randint(0, 256, (2, 8, 6, 3), dtype=torch.uint8)
    x = preprocess(frames)
    assert x.shape == (2, 3, 8, 6) and x.dtype == torch.float32 and x.is_contiguous()
    ref = frames.permute(0, 3, 1, 2).float() / 255 - 0.5
    torch.testing.assert_close(x, ref)
    xc = preprocess(frames, channels_last=True)
    assert xc.is_contiguous(memory_format=torch.channels_last)
    torch.testing.assert_close(xc, ref)


def test_preprocess_imagenet():
    frames = torch.randint(0, 256, (2, 4, 4, 3), dtype=torch.uint8)
    x = preprocess(frames, mode="imagenet")
    mean = torch.tensor(IMAGENET_MEAN).view(1, 3, 1, 1)
    std = torch.tensor(IMAGENET_STD).view(1, 3, 1, 1)
    ref = (frames.permute(0, 3, 1, 2).float() / 255 - mean) / std
    torch.testing.assert_close(x, ref)


def test_preprocess_5d_and_errors():
    frames = torch.zeros(2, 4, 8, 8, 3, dtype=torch.uint8)  # (B, T, H, W, C)
    assert preprocess(frames).shape == (2, 4, 3, 8, 8)
    with pytest.raises(TypeError, match="uint8"):
        preprocess(frames.float())
    with pytest.raises(ValueError, match="mode"):
        preprocess(frames, mode="bogus")


# ---------------------------------------------------------------- factory
def test_build_encoder():
    assert isinstance(build_encoder("resnet18", state_dim=4, freeze=3), ResNetEncoder)
    cnn = build_encoder("cnn", state_dim=2, freeze=1, hidden=64)
    assert isinstance(cnn, CNNEncoder) and cnn(torch.randn(1, 3, 32, 32)).shape == (1, 2)
    with pytest.raises(ValueError, match="unknown encoder"):
        build_encoder("vgg")
    with pytest.raises(ValueError, match="state_dim"):
        build_encoder("cnn", state_dim=0)
    with pytest.raises(ValueError, match="state_dim"):
        ResNetEncoder(state_dim=0)
    with pytest.raises(ValueError, match="pretrained"):
        build_encoder("cnn", pretrained=True)
    with pytest.raises(ValueError, match=r"backbone\.freeze"):
        build_encoder("resnet18", freeze=12)
