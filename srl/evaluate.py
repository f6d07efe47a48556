"""``srl-evaluate <run folder | checkpoint>``: recompute every metric and figure of a finished run
(:mod:`srl.evaluation`) and update its ``metrics.json``."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from srl.build import build_datamodule, build_module
from srl.errors import CheckpointError, exit_user_error, user_error_message
from srl.evaluation import evaluate_module, load_run
from srl.methods import METHODS

PROG = "srl-evaluate"


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog=PROG, description="Evaluate a trained representation: all "
                                "metrics on all frames and on the validation episodes, figures, metrics.json.")
    p.add_argument("target", help="run folder (outputs/train/...) or a .ckpt inside one")
    p.add_argument("--k", type=int, default=None, help="k of the KNN-MSE (default: the run's knn_k)")
    p.add_argument("--no-nieqa", action="store_true", help="skip NIEQA")
    p.add_argument("--no-viewer", action="store_true", help="do not write viewer.html (the interactive viewer)")
    p.add_argument("--out", default=None, help="output folder (default: the run folder)")
    args = p.parse_args(argv)
    try:
        return evaluate(args)
    except Exception as exc:  # a user error (srl.errors): one line, exit 2; a bug keeps its traceback
        message = user_error_message(exc)
        if message is None:
            raise
        exit_user_error(PROG, message)


def evaluate(args) -> int:
    target = Path(args.target)
    if not target.exists():
        exit_user_error(PROG, f"{target}: no such run folder or checkpoint")
    cfg, run_dir, module = load_run(target)
    spec = METHODS[cfg.method.name]
    if module is None and spec.module is not None and not spec.trains and not spec.refit:
        exit_user_error(PROG, f"{run_dir}: {spec.name} runs keep no checkpoint; rerun srl-train method={spec.name}")
    old = run_dir / "metrics.json"
    try:
        base = json.loads(old.read_text()) if old.exists() else {}
    except ValueError as e:
        raise CheckpointError(f"{old}: not valid JSON ({e}); move it away to evaluate the run afresh") from e
    data_dir = (base.get("config") or {}).get("dataset_dir") or str(cfg.dataset.dir)
    dm = build_datamodule(cfg, Path(data_dir))
    dm.setup("fit")
    if module is None and spec.refit:  # no checkpoint: refit (deterministic) on the training frames
        module = build_module(cfg, dm)
    out = Path(args.out) if args.out else run_dir
    out.mkdir(parents=True, exist_ok=True)
    metrics = evaluate_module(module, dm, out, k=args.k or int(cfg.knn_k), nieqa=not args.no_nieqa,
                              viewer=not args.no_viewer)
    base.update(metrics)
    (out / "metrics.json").write_text(json.dumps(base, indent=2, default=float))
    v = metrics["val"]
    nieqa = "; ".join(f"NIEQA {key[6:]} " + (f"{v[key]:.3f}" if v[key] is not None else
                                              f"not computable ({v['not_computable'][key]})")
                      for key in ("nieqa_local", "nieqa_global") if key in v)
    print(f"val KNN-MSE {v['knn_mse']:.4g} (floor {v['knn_mse_floor']:.4g}, ratio {v['knn_mse_ratio']:.2f})"
          f"{'; ' + nieqa if nieqa else ''}; written {out / 'metrics.json'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
