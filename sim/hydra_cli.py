"""One-line errors for the project's Hydra command lines (``srl-generate``, ``srl-train``, ``srl-rl``).

Hydra reports a config that cannot be composed (``dataset=nope``, a key that does not exist, a malformed
override) in several lines and exits 1. :func:`check_overrides` composes the command line's overrides first
with Hydra's own compose API and turns such a failure into ``<prog>: error: <message>`` and exit status 2,
like every other user error. Command lines with flags (``--help``, ``--cfg``, ``-m`` …) are left to Hydra.
Here in ``sim/`` because ``sim`` sits below ``srl`` (both use it) and imports nothing from it.
"""

from __future__ import annotations

import sys


def check_overrides(prog: str, config_dir: str, config_name: str, argv: list[str] | None = None) -> None:
    argv = sys.argv[1:] if argv is None else list(argv)
    if any(a.startswith("-") for a in argv):
        return
    overrides = [a for a in argv if not a.lstrip("+~").startswith(("hydra.", "hydra/"))]
    from hydra import compose, initialize_config_dir
    from hydra.errors import HydraException
    from omegaconf.errors import OmegaConfBaseException

    try:
        with initialize_config_dir(config_dir=config_dir, version_base="1.3"):
            compose(config_name=config_name, overrides=overrides)
    except (HydraException, OmegaConfBaseException) as exc:
        text = str(exc).split("Config search path")[0]  # Hydra's search-path listing is for Hydra's developers
        message = " ".join(text.split()) or type(exc).__name__
        print(f"{prog}: error: {message}", file=sys.stderr, flush=True)
        sys.exit(2)
