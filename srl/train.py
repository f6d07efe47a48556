"""``srl-train``: compose the config (Hydra) and run one training job (:func:`srl.training.run`)."""

from __future__ import annotations

import warnings

import hydra
from omegaconf import DictConfig

from sim.hydra_cli import check_overrides
from srl.build import CONF_DIR
from srl.errors import exit_user_error, user_error_message
from srl.training import run


@hydra.main(config_path=CONF_DIR, config_name="train", version_base="1.3")
def _main(cfg: DictConfig) -> float:
    warnings.filterwarnings("ignore", message=".*LeafSpec.*")
    warnings.filterwarnings("ignore", message=".*log_every_n_steps.*")
    from hydra.core.hydra_config import HydraConfig
    from hydra.types import RunMode

    try:
        metrics = run(cfg)
    except Exception as exc:  # a user error (srl.errors): one line, exit 2; a bug keeps its traceback
        message = user_error_message(exc)
        if message is None or HydraConfig.get().mode == RunMode.MULTIRUN:
            raise
        exit_user_error("srl-train", message)
    return float(metrics["val"]["knn_mse"]) if "val" in metrics else float("nan")  # DDP rank > 0: nothing


def main():
    """The console script: a config Hydra cannot compose is one line (sim.hydra_cli), then Hydra's main."""
    check_overrides("srl-train", CONF_DIR, "train")
    return _main()


if __name__ == "__main__":
    main()
