"""A run's decoder (:class:`srl.priors.decoder.ConvDecoder`) exported for ``viewer.html``'s latent traversal (issue 40):
int8 weights (symmetric, one scale per output channel) with the eval-mode batch norms folded into per-channel
multipliers and biases, and the inverse of the input normalisation as a last per-channel affine, so that the page's
plain-JS forward pass (``viewer.js``: ``decodeState``) gives the decoded frame in [0, 255]. :func:`decode_exported`
is the same forward pass in numpy (the reference the browser test and :func:`export_decoder`'s checks compare with).

An export is ``{"spec": {...}, "arrays": {name: numpy array}}``: ``spec`` JSON (the layers, the state columns the
decoder reads, the image size), ``arrays`` the weights, packed into the page with the other arrays.
"""

from __future__ import annotations

import numpy as np
import torch
from torch import nn

from srl.backbones import IMAGENET_MEAN, IMAGENET_STD
from srl.priors.decoder import ConvDecoder

__all__ = ["export_decoder", "decode_exported", "module_decoder"]


def module_decoder(module) -> dict | None:
    """The export of ``module``'s state decoder (its ``state_decoder()``: the autoencoder's, the VAE's, the
    reconstruction head of a priors run, on its slice of the state for a split state), or None for a module with
    none."""
    found = getattr(module, "state_decoder", None)
    found = found() if callable(found) else None
    if found is None:
        return None
    decoder, start, stop = found
    return export_decoder(decoder, str(module.hparams.get("normalize", "simple")), columns=(start, stop))


def _quantize(w: np.ndarray, axis: int) -> tuple[np.ndarray, np.ndarray]:
    """(int8 weights, per-slice scale along ``axis``): symmetric, ``w ≈ q * scale``."""
    other = tuple(i for i in range(w.ndim) if i != axis)
    scale = np.abs(w).max(axis=other) / 127.0
    scale = np.where(scale > 0, scale, 1.0).astype(np.float32)
    shape = [1] * w.ndim
    shape[axis] = -1
    q = np.clip(np.rint(w / scale.reshape(shape)), -127, 127).astype(np.int8)
    return q, scale


@torch.no_grad()
def export_decoder(decoder: ConvDecoder, normalize: str = "simple", columns: tuple[int, int] | None = None) -> dict:
    """The export (module docstring) of ``decoder`` (eval mode is assumed: batch norms use their running
    statistics); ``normalize``: the input normalisation it reconstructs ("simple" or "imagenet"); ``columns``:
    the state dimensions ``start:stop`` it decodes (default: all)."""
    if not isinstance(decoder, ConvDecoder):
        raise TypeError(f"export_decoder: expected a ConvDecoder, got {type(decoder).__name__}")
    fc = decoder.fc[0]
    arrays: dict[str, np.ndarray] = {}
    q, scale = _quantize(fc.weight.float().numpy(), axis=0)
    arrays["fc_q"], arrays["fc_mult"], arrays["fc_bias"] = q, scale, fc.bias.float().numpy().astype(np.float32)
    layers, cur = [], None
    for m in decoder.deconv:
        if isinstance(m, nn.ConvTranspose2d):
            w = m.weight.float().numpy()  # (in, out, k, k)
            q, scale = _quantize(w, axis=1)
            cur = {"in": int(w.shape[0]), "out": int(w.shape[1]), "k": int(m.kernel_size[0]),
                   "stride": int(m.stride[0]), "pad": int(m.padding[0]), "act": None,
                   "_q": q.transpose(0, 2, 3, 1).copy(),  # (in, k, k, out): the page's loop runs over out innermost
                   "_mult": scale, "_bias": (m.bias.float().numpy() if m.bias is not None
                                             else np.zeros(w.shape[1], np.float32))}
            layers.append(cur)
        elif isinstance(m, nn.BatchNorm2d):
            g = (m.weight.float() / torch.sqrt(m.running_var.float() + m.eps)).numpy()
            cur["_mult"] = cur["_mult"] * g
            cur["_bias"] = (cur["_bias"] - m.running_mean.float().numpy()) * g + m.bias.float().numpy()
        elif isinstance(m, nn.ReLU):
            cur["act"] = "relu"
        elif isinstance(m, nn.Tanh):
            cur["act"] = "tanh"
        else:
            raise TypeError(f"export_decoder: no export for {type(m).__name__} layers")
    for i, layer in enumerate(layers):
        arrays[f"l{i}_q"] = layer.pop("_q")
        arrays[f"l{i}_mult"] = layer.pop("_mult").astype(np.float32)
        arrays[f"l{i}_bias"] = np.asarray(layer.pop("_bias"), dtype=np.float32)
    if normalize == "imagenet":  # the inverse of srl.backbones.preprocess, as srl.report.evaluation.to_image
        post = (np.asarray(IMAGENET_STD, np.float32), np.asarray(IMAGENET_MEAN, np.float32))
    else:
        post = (np.ones(3, np.float32), np.full(3, 0.5, np.float32))
    arrays["post_mult"], arrays["post_bias"] = post
    start, stop = columns if columns is not None else (0, decoder.state_dim)
    spec = {"columns": [int(start), int(stop)], "start": int(decoder.start), "channels": int(decoder.channels[0]),
            "image_size": int(decoder.image_size), "layers": layers, "normalize": normalize,
            "weights": "int8, one scale per output channel; batch norms folded"}
    return {"spec": spec, "arrays": arrays}


def decode_exported(export: dict, states: np.ndarray) -> np.ndarray:
    """The exported decoder's frames (n, H, W, 3) uint8 of full states (n, d) (numpy: the page's forward pass)."""
    spec, a = export["spec"], export["arrays"]
    z = np.atleast_2d(np.asarray(states, np.float32))[:, slice(*spec["columns"])]
    h = z @ (a["fc_q"].astype(np.float32) * a["fc_mult"][:, None]).T + a["fc_bias"]
    s, c = spec["start"], spec["channels"]
    x = torch.from_numpy(np.maximum(h, 0).reshape(-1, c, s, s))
    for i, layer in enumerate(spec["layers"]):
        w = a[f"l{i}_q"].astype(np.float32).transpose(0, 3, 1, 2) * a[f"l{i}_mult"][None, :, None, None]
        x = torch.nn.functional.conv_transpose2d(x, torch.from_numpy(np.ascontiguousarray(w)),
                                                 torch.from_numpy(a[f"l{i}_bias"]), stride=layer["stride"],
                                                 padding=layer["pad"])
        x = torch.relu(x) if layer["act"] == "relu" else torch.tanh(x) if layer["act"] == "tanh" else x
    img = x.numpy().transpose(0, 2, 3, 1) * a["post_mult"] + a["post_bias"]
    return np.clip(np.rint(img * 255), 0, 255).astype(np.uint8)
