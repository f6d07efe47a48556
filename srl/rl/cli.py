"""``srl-rl``: compose the RL config (Hydra, ``conf/rl.yaml``) and run one RL job (:func:`srl.rl.job.run`).

    srl-rl env=static_button_distractors obs=ground_truth total_steps=100000 seed=0
    srl-rl obs=learned run=outputs/train/static_button_distractors/priors/<time>
"""

from __future__ import annotations

import sys
from pathlib import Path

import hydra
from hydra.core.hydra_config import HydraConfig
from hydra.types import RunMode
from omegaconf import DictConfig

from sim.hydra_cli import check_overrides
from srl.rl.job import RLConfigError, run

# absolute, so that the console script finds the configs from any working directory (srl.run.build.CONF_DIR, without
# importing Lightning: a refused config answers at once)
CONF_DIR = str(Path(__file__).resolve().parents[2] / "conf")


@hydra.main(config_path=CONF_DIR, config_name="rl", version_base="1.3")
def _main(cfg: DictConfig) -> float:

    try:
        out = run(cfg)
    except RLConfigError as exc:
        if HydraConfig.get().mode == RunMode.MULTIRUN:
            raise
        print(f"srl-rl: error: {exc}", file=sys.stderr)
        sys.exit(2)
    return float(out["success_rate"])


def main():
    """The console script: a config Hydra cannot compose is one line (sim.hydra_cli), then Hydra's main."""
    check_overrides("srl-rl", CONF_DIR, "rl")
    return _main()


if __name__ == "__main__":
    main()
