"""What srl-zoo's model losses (issue 19) add to a training step of the five priors: the step time of the five
priors alone and with each added loss (``priors.weights.<loss>=1``), on the same batches, in the same run.

    PYTHONPATH=. python bench/bench_losses.py [--data DIR] [--rounds 5] [--steps 5] [--threads 2]

One step = what ``PriorsModule.training_step`` does, without Lightning's loop and logging: the pair masks, the encoder
on the step's distinct frames, every enabled loss, backward and an Adam step, at the cpu profile (small CNN, 64 px,
64 transitions a step, the precision srl-train would use here). The configurations are interleaved step by step
(so that a change of the machine's load hits all of them alike), timed in wall seconds, or in CPU seconds of this
process with ``--clock cpu`` (on a loaded machine: with ``--threads 1``, since with more threads the CPU time also
counts the threads' spin-waits for a descheduled sibling). The table gives each configuration's step time, median
[min-max] over ``--rounds`` × ``--steps`` steps, and its ratio to the five priors' step on the same batch, timed
just before it (paired ratios: a slow change of the load cancels out), median [quartiles]. The goal of issue 19:
each added loss at most 10 % of the five-prior step. ``--data``: a 64 px dataset folder (default:
``data/small_button-64px``, generated when missing, as ``srl-train`` does). ``--only "five priors,+ reconstruction
of 8 frames"`` times a subset of the rows. A last row times the reconstruction's decoder alone (forward, MSE and
backward on 8 states, no encoder, no Adam), interleaved with the others and paired with the same five-prior step:
the floor of what decoding 8 frames can cost with this decoder.
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time
from pathlib import Path

import torch

ROOT = Path(__file__).resolve().parent.parent
if str(ROOT) not in sys.path:  # `python bench/bench_losses.py` from the project root
    sys.path.insert(0, str(ROOT))

from bench.loop_common import build, load_avg  # noqa: E402
from srl.run.build import resolve_precision  # noqa: E402

#: row label -> the overrides added to the five priors
ADDED = {"five priors": [], "+ inverse": ["priors.weights.inverse=1"], "+ forward": ["priors.weights.forward=1"],
         "+ reward": ["priors.weights.reward=1"], "+ reconstruction": ["priors.weights.reconstruction=1"],
         "+ reconstruction of 8 frames": ["priors.weights.reconstruction=1", "priors.reconstruction_frames=8"],
         "+ reconstruction of 16 frames": ["priors.weights.reconstruction=1", "priors.reconstruction_frames=16"],
         "+ inverse + forward + reward": ["priors.weights.inverse=1", "priors.weights.forward=1",
                                          "priors.weights.reward=1"]}
BASE = ["priors=five", "backbone=cnn", "image_size=64", "batch_size=64"]


def ensure_data(path: Path) -> Path:
    if (path / "dataset.json").exists():
        return path
    from sim.record import generate_dataset

    print(f"[bench_losses] generating {path} (small_button)", flush=True)
    return generate_dataset(scene="static_button_distractors", out_dir=path, episodes=20, steps=60, image_size=64,
                            seed=0, workers=1, name="small_button", quiet=True)


def train_step(module, opt, batch, autocast: bool) -> float:
    """One optimiser step of ``module`` (a PriorsModule) on ``batch``; the loss value."""
    opt.zero_grad(set_to_none=True)
    with torch.autocast("cpu", dtype=torch.bfloat16, enabled=autocast):
        pairs = module.batch_pairs(batch)
        s_all = module.encode(batch["frames"])
        frames, rows = module.frame_targets(batch["frames"])
        losses, _ = module.prior_losses(s_all, batch, pairs, frames, rows)
        loss = sum(module.weights[k] * v for k, v in losses.items() if module.weights.get(k))
    loss.backward()
    opt.step()
    return float(loss.detach())


DECODER_ROW = "decoder alone, 8 frames"


def decoder_step(decoder, z: torch.Tensor, target: torch.Tensor, autocast: bool) -> None:
    """The reconstruction's decoder alone: forward on the states ``z``, MSE to ``target``, backward (its gradients
    cleared first, as :func:`train_step` does, so that no step accumulates into the last one's)."""
    decoder.zero_grad(set_to_none=True)
    with torch.autocast("cpu", dtype=torch.bfloat16, enabled=autocast):
        loss = (decoder(z).float() - target).square().mean()
    loss.backward()


def measure(data: Path, rounds: int, steps: int, warmup: int, rows: dict[str, list[str]] | None = None,
            extra: list[str] | None = None, clock=time.perf_counter,
            decoder: bool = False) -> tuple[dict[str, list[float]], dict]:
    """{row: [ms of each timed step, in the same order for every row]} and what was measured (frames a step,
    precision). ``clock``: ``time.perf_counter`` (wall) or ``time.process_time`` (this process's CPU time).
    ``decoder``: also the row :data:`DECODER_ROW` (:func:`decoder_step` of a fresh reconstruction decoder)."""
    rows = rows or ADDED
    systems, batches, info = {}, None, {}
    for label, overrides in rows.items():
        cfg, dm, module = build([*BASE, *(extra or []), *overrides], str(data))
        if batches is None:  # the same batches for every configuration: the five priors' sampler
            batches = []
            for b in dm.train_dataloader():
                batches.append(b)
                if len(batches) == steps:
                    break
            info = {"frames": statistics.mean(len(b["frames"]) for b in batches),
                    "transitions": statistics.mean(len(b["idx_t"]) for b in batches),
                    "precision": resolve_precision(cfg.precision, "cpu")}
        module.train()
        opt = torch.optim.Adam([p for p in module.parameters() if p.requires_grad], lr=1e-3)
        systems[label] = (module, opt)
    autocast = info["precision"] == "bf16-mixed"
    for module, opt in systems.values():
        for i in range(warmup):
            train_step(module, opt, batches[i % len(batches)], autocast)
    times = {label: [] for label in systems}
    if decoder:
        from srl.priors.decoder import ConvDecoder

        module = next(iter(systems.values()))[0]
        dec = ConvDecoder(int(module.hparams.state_dim), int(module.hparams.image_size)).train()
        gen = torch.Generator().manual_seed(0)
        z = torch.randn(8, int(module.hparams.state_dim), generator=gen)
        target = module.prepare(batches[0]["frames"][:8]).float()
        for _ in range(warmup):
            decoder_step(dec, z, target, autocast)
        times[DECODER_ROW] = []
    for _ in range(rounds):
        for b in batches:  # interleaved step by step: a change of the machine's load hits every configuration
            for label, (module, opt) in systems.items():
                t = clock()
                train_step(module, opt, b, autocast)
                times[label].append(1e3 * (clock() - t))
            if decoder:
                t = clock()
                decoder_step(dec, z, target, autocast)
                times[DECODER_ROW].append(1e3 * (clock() - t))
    return times, info


def _quartiles(xs: list[float]) -> tuple[float, float, float]:
    if len(xs) < 2:
        return xs[0], xs[0], xs[0]
    q = statistics.quantiles(xs, n=4, method="inclusive")
    return q[0], statistics.median(xs), q[2]


def table(times: dict[str, list[float]]) -> list[str]:
    """Markdown rows: ms per step, median [min-max] over every timed step; the paired ratio to the five priors (each
    step ÷ the five priors' step on the same batch just before it: slow changes of the load cancel), median
    [quartiles]; and the added time in % of the five-prior step (from the median paired ratio)."""
    base = times.get("five priors")
    out = ["| losses | ms / step, median [min-max] | ÷ five priors, paired: median [quartiles] | added |",
           "|---|---|---|---|"]
    for label, ts in times.items():
        med = statistics.median(ts)
        if base and label != "five priors":
            q1, ratio, q3 = _quartiles([x / b for x, b in zip(ts, base, strict=True)])
            # the decoder row is a part of a step, not a step: its whole time is what it adds
            added = 100 * (ratio if label == DECODER_ROW else ratio - 1)
            cell, added = f"{ratio:.3f} [{q1:.3f}-{q3:.3f}]", f"{added:+.1f} %"
        else:
            cell, added = "1", "–"
        out.append(f"| {label} | {med:.1f} [{min(ts):.1f}-{max(ts):.1f}] | {cell} | {added} |")
    return out


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--data", default=str(ROOT / "data" / "small_button-64px"))
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--steps", type=int, default=5, help="batches a round (the same ones for every configuration)")
    ap.add_argument("--warmup", type=int, default=2)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--clock", choices=("cpu", "wall"), default="wall",
                    help="wall: wall seconds (default); cpu: the process's CPU seconds, steadier on a loaded machine "
                         "with --threads 1 (with more threads it also counts their spin-waits)")
    ap.add_argument("--only", default=None, help="comma-separated row labels to time (default: every row); "
                    f"known: {', '.join(ADDED)}")
    ap.add_argument("overrides", nargs="*", help="srl-train overrides for every configuration (e.g. state_dim=2)")
    args = ap.parse_args(argv)
    rows = ADDED
    if args.only:
        labels = [x.strip() for x in args.only.split(",") if x.strip()]
        unknown = [x for x in labels if x not in ADDED]
        if unknown:
            ap.error(f"--only: unknown row {unknown[0]!r} (known: {', '.join(ADDED)})")
        rows = {"five priors": [], **{k: ADDED[k] for k in labels}}
    torch.set_num_threads(args.threads)
    data = ensure_data(Path(args.data))
    load_before = load_avg()
    clock = time.process_time if args.clock == "cpu" else time.perf_counter
    times, info = measure(data, args.rounds, args.steps, args.warmup, rows=rows, extra=args.overrides, clock=clock,
                          decoder=True)
    print(f"\n## Step time: five priors + srl-zoo's model losses ({data.name}, small CNN 64 px, "
          f"{info['transitions']:.0f} transitions = {info['frames']:.0f} distinct frames a step, {info['precision']}, "
          f"{args.threads} torch threads, {args.clock} clock, {args.rounds} rounds of {args.steps} steps interleaved "
          f"step by step; load average {load_before} before, {load_avg()} after, {os.cpu_count()} cores)\n")
    print("\n".join(table(times)))


if __name__ == "__main__":
    main()
