"""``srl-train``: compose the config (Hydra) and run one training job (:func:`srl.training.run`)."""

from __future__ import annotations

import sys
import warnings

import hydra
from omegaconf import DictConfig

from srl.build import CONF_DIR
from srl.config import ConfigError
from srl.training import run


@hydra.main(config_path=CONF_DIR, config_name="train", version_base="1.3")
def main(cfg: DictConfig) -> float:
    warnings.filterwarnings("ignore", message=".*LeafSpec.*")
    warnings.filterwarnings("ignore", message=".*log_every_n_steps.*")
    from hydra.core.hydra_config import HydraConfig
    from hydra.types import RunMode

    try:
        metrics = run(cfg)
    except ConfigError as exc:
        if HydraConfig.get().mode == RunMode.MULTIRUN:
            raise
        print(f"srl-train: error: {exc}", file=sys.stderr)
        sys.exit(2)
    return float(metrics["val"]["knn_mse"])


if __name__ == "__main__":
    main()
