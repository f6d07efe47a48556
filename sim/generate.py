"""``srl-generate``: record a dataset with a scene's exploration policy (:mod:`sim.record`).

    srl-generate dataset=mobile_robot image_size=64 workers=2
    python -m sim.generate dataset=tiny_button data_root=/tmp/data workers=1
"""

from __future__ import annotations

import sys
from pathlib import Path

import hydra

from sim.format import DatasetError
from sim.hydra_cli import check_overrides
from sim.record import GenerateError, generate_from_config

# absolute, so that the console script finds the configs from any working directory
CONF_DIR = str(Path(__file__).resolve().parent.parent / "conf")


# -------------------------------------------------------------------------------------------- CLI
@hydra.main(config_path=CONF_DIR, config_name="generate", version_base="1.3")
def _main(cfg) -> None:
    """``srl-generate``: see ``conf/generate.yaml`` for the options."""
    try:
        generate_from_config(cfg)
    except (GenerateError, DatasetError) as e:  # the user's: one line, exit 2; anything else keeps its traceback
        message = " ".join(line.strip() for line in str(e).splitlines() if line.strip())
        print(f"srl-generate: error: {message}", file=sys.stderr, flush=True)
        sys.exit(2)


def main():
    """The console script: a config Hydra cannot compose is one line (sim.hydra_cli), then Hydra's main."""
    check_overrides("srl-generate", CONF_DIR, "generate")
    return _main()


if __name__ == "__main__":
    main()
