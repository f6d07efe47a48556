"""The training loop against the bare model: frames/s of the real Lightning loop ÷ img/s of a bare
fwd + bwd + Adam step of the same encoder on the same batches, in every bare mode (fp32, channels_last, bf16).

    PYTHONPATH=. python bench/bench_loop.py                     # cnn and resnet18 at 64 px, 3 rounds
    PYTHONPATH=. python bench/bench_loop.py --backbones cnn --rounds 5 --data DIR
    PYTHONPATH=. python bench/bench_loop.py --backbones efficientnet_lite0 --data128 DIR   # profile=pretrained
    make bench-loop

The loop is ``srl-train``'s (same config composition, datamodule, module, precision, CSV logger; five priors,
static_button_distractors) with validation and checkpoints off, for ``--warmup + --steps`` steps; its rate
counts the distinct frames each step encodes (about 2 per transition). The loop runs with the defaults of the
config (``--loop-overrides`` changes them, e.g. ``channels_last=false precision=32-true`` for the old ones).
The bare modes and the loop are interleaved (round 1: bare modes, loop; round 2: ...), and the ratio
loop / best bare mode is taken within each round: the table gives its median and [min-max] over rounds.
The breakdown gives where the loop's step time goes, in ms per step (see ``loop_common.time_loop``).
``efficientnet_lite0`` runs ``profile=pretrained``'s "3f" columns (128 px, the whole trunk frozen and its outputs
cached): its loop reads the cache, so its bare step is the trainable part (pooling + FC head) on the trunk's outputs.
"""

from __future__ import annotations

import argparse
import statistics

import torch

from bench.loop_common import (
    DEFAULT_DATA,
    MODES,
    build,
    compose_cfg,
    load_avg,
    sample_batches,
    spread,
    time_bare,
    time_loop,
    use_cpu_clock,
)
from srl.run.build import resolve_precision

BACKBONES = {"cnn": ["backbone=cnn"], "resnet18": ["backbone=resnet18"],
             # profile=pretrained's "3f" columns: the whole trunk frozen and cached, the FC head trains (128 px)
             "efficientnet_lite0": ["profile=pretrained", "experiment=cols/priors5_freeze3",
                                    "backbone.frozen_cache=on"]}
STEPS = {"cnn": (12, 3), "resnet18": (6, 2), "efficientnet_lite0": (12, 3)}  # measured steps, warmup steps


def run_backbone(name: str, args, device: str = "cpu") -> dict:
    steps, warmup = (args.steps, args.warmup) if args.steps else STEPS[name]
    overrides = ["dataset=static_button_distractors", "priors=five", "method=priors", *BACKBONES[name],
                 *args.loop_overrides]
    data = args.data128 if int(cfg_image_size(overrides)) == 128 else args.data
    cfg, dm, module = build(overrides, data)
    batches = sample_batches(dm, 8)
    # a loop that reads the frozen-prefix cache is compared with the bare trainable part on the prefix's outputs
    rest = str(cfg.backbone.frozen_cache) == "on" and int(cfg.backbone.freeze) > 0
    rounds = []
    for _ in range(args.rounds):
        bare = {m: time_bare(module, batches, m, steps, warmup, device, from_prefix=rest) for m in args.modes}
        _, dm, module = build(overrides, data)  # a fresh module and sampler for every loop run
        loop = time_loop(cfg, dm, module, steps, warmup, device)
        best = max(bare, key=bare.get)
        rounds.append({"bare": bare, "loop": loop, "best": best, "ratio": loop["fps"] / bare[best]})
    return {"name": name + (" (trainable part, cached prefix)" if rest else ""), "cfg": cfg, "rounds": rounds}


def cfg_image_size(overrides: list[str]) -> int:
    """The image size the config composes to with ``overrides`` (which dataset folder the run needs)."""
    return int(compose_cfg(overrides).image_size)


def report(results: list[dict], args, where: str) -> str:
    lines = [f"# loop ÷ bare fwd+bwd+Adam ({where}, torch {torch.__version__}, {args.rounds} rounds, "
             f"load avg {load_avg()})", "",
             "| encoder | loop settings | frames/step | loop frames/s | " + " | ".join(
                 f"bare {m} img/s" for m in args.modes) + " | loop ÷ best bare | loop ÷ bare same mode |",
             "|---|---|---|---|" + "---|" * len(args.modes) + "---|---|"]
    for r in results:
        c, rs = r["cfg"], r["rounds"]
        prec = resolve_precision(c.precision, args.device)
        same = ("bf16" if "bf16" in str(prec) else "fp32") + ("+cl" if c.channels_last else "")
        fps = [x["loop"]["fps"] for x in rs]
        bare = {m: [x["bare"][m] for x in rs] for m in args.modes}
        same_ratio = [x["loop"]["fps"] / x["bare"][same] for x in rs] if same in args.modes else None
        lines.append(f"| {r['name']} {c.image_size}px freeze={c.backbone.freeze} | {prec}, channels_last="
                     f"{str(c.channels_last).lower()} | "
                     f"{statistics.mean(x['loop']['frames_per_step'] for x in rs):.0f} "
                     f"| {statistics.median(fps):.0f} | "
                     + " | ".join(f"{statistics.median(v):.0f}" for v in bare.values())
                     + f" | {spread([x['ratio'] for x in rs])} (best: "
                     + "/".join(sorted({x['best'] for x in rs})) + ") | "
                     + (spread(same_ratio) if same_ratio else "n/a") + " |")
    lines += ["", "Where the loop's step time goes (ms per step, median over rounds):", "",
              "| encoder | step | model (fwd+loss+bwd+Adam) | between steps (data fetch + Lightning) | pair masks "
              "| preprocess | logging |", "|---|---|---|---|---|---|---|"]
    for r in results:
        ms = {k: statistics.median(x["loop"]["ms"][k] for x in r["rounds"]) for k in r["rounds"][0]["loop"]["ms"]}
        lines.append(f"| {r['name']} | {ms['step']:.1f} | {ms['model']:.1f} ({ms['model'] / ms['step']:.0%}) | "
                     f"{ms['between']:.1f} ({ms['between'] / ms['step']:.0%}) | {ms['pairs']:.1f} | "
                     f"{ms['prepare']:.1f} | {ms['log']:.1f} |")
    return "\n".join(lines)


def parse(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--data", default=DEFAULT_DATA, help="a static_button_distractors dataset folder (64 px)")
    ap.add_argument("--data128", default="data/static_button_distractors-128px",
                    help="the same scene at 128 px, for encoders whose config is 128 px (efficientnet_lite0)")
    ap.add_argument("--backbones", default="cnn,resnet18", help=f"comma-separated, of {', '.join(BACKBONES)}")
    ap.add_argument("--modes", default=",".join(MODES), help="bare modes to compare against")
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--steps", type=int, default=0, help="measured steps (default: per encoder)")
    ap.add_argument("--warmup", type=int, default=3)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--cpu-time", action="store_true", help="rates per CPU second of this process (use with "
                    "--threads 1 on a shared machine) instead of per wall second")
    ap.add_argument("--loop-overrides", nargs="*", default=[], help="srl-train overrides for the loop")
    args = ap.parse_args(argv)
    args.modes = args.modes.split(",")
    args.device = "cpu"
    return args


def main(argv=None) -> None:
    args = parse(argv)
    torch.set_num_threads(args.threads)
    use_cpu_clock(args.cpu_time)
    results = [run_backbone(b, args) for b in args.backbones.split(",")]
    clock = "CPU seconds of the process" if args.cpu_time else "wall seconds"
    print(report(results, args, f"CPU, {args.threads} threads, rates per {clock}"))


if __name__ == "__main__":
    main()
