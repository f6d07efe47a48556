"""``srl-evaluate <run folder | checkpoint>``: recompute every metric and figure of a finished run
(:mod:`srl.evaluation`) and update its ``metrics.json``."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from srl.baselines import METHODS as BASELINES
from srl.build import build_datamodule, build_module
from srl.evaluation import evaluate_module, load_run


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="srl-evaluate", description="Evaluate a trained representation: all "
                                "metrics on all frames and on the validation episodes, figures, metrics.json.")
    p.add_argument("target", help="run folder (outputs/train/...) or a .ckpt inside one")
    p.add_argument("--k", type=int, default=None, help="k of the KNN-MSE (default: the run's knn_k)")
    p.add_argument("--no-nieqa", action="store_true", help="skip NIEQA")
    p.add_argument("--out", default=None, help="output folder (default: the run folder)")
    args = p.parse_args(argv)
    target = Path(args.target)
    if not target.exists():
        p.error(f"{target}: no such run folder or checkpoint")
    cfg, run_dir, module = load_run(target)
    if module is None and cfg.method.name == "untrained":
        print("srl-evaluate: untrained runs keep no checkpoint; rerun srl-train method=untrained", file=sys.stderr)
        return 2
    old = run_dir / "metrics.json"
    base = json.loads(old.read_text()) if old.exists() else {}
    data_dir = (base.get("config") or {}).get("dataset_dir") or str(cfg.dataset.dir)
    dm = build_datamodule(cfg, Path(data_dir))
    dm.setup("fit")
    if module is None and cfg.method.name in BASELINES:  # no checkpoint: refit (deterministic) on the training frames
        module = build_module(cfg, dm)
    out = Path(args.out) if args.out else run_dir
    out.mkdir(parents=True, exist_ok=True)
    metrics = evaluate_module(module, dm, out, k=args.k or int(cfg.knn_k), nieqa=not args.no_nieqa)
    base.update(metrics)
    (out / "metrics.json").write_text(json.dumps(base, indent=2, default=float))
    v = metrics["val"]
    print(f"val KNN-MSE {v['knn_mse']:.4g} (floor {v['knn_mse_floor']:.4g}, ratio {v['knn_mse_ratio']:.2f}); "
          f"NIEQA local {v.get('nieqa_local', float('nan')):.3f} global {v.get('nieqa_global', float('nan')):.3f}; "
          f"written {out / 'metrics.json'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
