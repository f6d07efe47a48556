"""The supervised baseline (``method=supervised``): the same encoder regressing the normalised ground truth."""

from __future__ import annotations

import torch
import torch.nn.functional as F

from srl.methods.encoder import EncoderModule
from srl.methods.registry import Method, register_method

__all__ = ["SupervisedModule"]


class SupervisedModule(EncoderModule):
    """MSE between the encoder output and the ground truth normalised with the training mean/std."""

    def __init__(self, gt_mean, gt_std, **kw):
        super().__init__(**kw)
        self.save_hyperparameters()
        self.register_buffer("gt_mean", torch.as_tensor(gt_mean, dtype=torch.float32), persistent=False)
        self.register_buffer("gt_std", torch.as_tensor(gt_std, dtype=torch.float32), persistent=False)

    def training_step(self, batch, batch_idx):
        target = (batch["state"].to(self.device) - self.gt_mean) / self.gt_std
        loss = F.mse_loss(self.encode(batch["frames"]), target)
        self.log("train/loss", loss, prog_bar=True, batch_size=len(target))
        return loss


def _build(cfg, dm, encoder: dict, settings=None) -> SupervisedModule:
    return SupervisedModule(gt_mean=dm.gt_mean.tolist(), gt_std=dm.gt_std.tolist(), **encoder)


register_method(Method("supervised", data="frames", trains=True, build=_build, module=SupervisedModule,
                       uses_labels=True))
