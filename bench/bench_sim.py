"""Recorder overhead and worker scaling of srl-generate, against bare rendering of the same scene.

    python bench/bench_sim.py                       # static_button_distractors, 64 and 224 px, 1 and 2 workers
    python bench/bench_sim.py --scene mobile_robot --sizes 64 --frames 3000

For every (size, workers):

- *bare*: ``workers`` processes each build the scene, reset it once and call ``env.render_frame()`` in a
  loop (started together behind a barrier); rate = all frames / the slowest process's loop time.
- *generator*: :func:`sim.generate.generate_dataset` (the code path of srl-generate) writing a real dataset
  into a temporary folder; rate = ``dataset.json``'s ``timing.frames_per_s``: frames / time from "every
  worker has built its scene" to "last episode streamed into frames.npy" (so it includes the policy, the
  env steps, rendering, copying the arrays, inter-process transfer, hashing and the frames.npy writes,
  and excludes worker start-up and the final arrays.npz / dataset.json write).  "overall" also includes
  start-up and the final write.

Goals: generator / bare >= 0.8 with one worker, generator(2 workers) / generator(1 worker) >= 1.7.
The numbers are noisy on a shared machine: the load average is printed with them, every measurement is
repeated (``--repeats``, bare rendering before and after every generator run; medians are reported), and
for one worker the ratio is also given in CPU time (``time.process_time``, less sensitive to other jobs
on the machine; the generator's CPU time includes its scene build and final write).
"""

from __future__ import annotations

import argparse
import json
import multiprocessing as mp
import os
import sys
import tempfile
import time
from pathlib import Path
from statistics import median

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from sim import scenes  # noqa: E402
from sim.record import generate_dataset  # noqa: E402


def _bare_loop(scene: str, size: int, frames: int, barrier=None, cpu: bool = False) -> float:
    env = scenes.make_env(scene, image_size=size)
    env.reset(seed=0)
    for _ in range(5):
        env.render_frame()
    if barrier is not None:
        barrier.wait()
    clock = time.process_time if cpu else time.perf_counter
    t = clock()
    for _ in range(frames):
        env.render_frame()
    elapsed = clock() - t
    env.close()
    return elapsed


def _bare_worker(scene, size, frames, barrier, results):
    results.put(_bare_loop(scene, size, frames, barrier))


def bare_rate(scene: str, size: int, frames: int, workers: int, cpu: bool = False) -> float:
    if workers == 1:
        return frames / _bare_loop(scene, size, frames, cpu=cpu)
    ctx = mp.get_context("spawn")
    barrier, results = ctx.Barrier(workers), ctx.SimpleQueue()
    per = frames // workers
    procs = [ctx.Process(target=_bare_worker, args=(scene, size, per, barrier, results)) for _ in range(workers)]
    for p in procs:
        p.start()
    times = [results.get() for _ in procs]
    for p in procs:
        p.join()
    return per * workers / max(times)


def generator_rate(scene: str, size: int, frames: int, workers: int, steps: int) -> tuple[float, float, float]:
    """(generator fps, overall fps, frames per CPU second of this process)."""
    episodes = max(2 * workers, round(frames / steps))
    with tempfile.TemporaryDirectory(prefix="bench_sim_") as tmp:
        t, c = time.perf_counter(), time.process_time()
        out = generate_dataset(scene, Path(tmp) / "ds", episodes=episodes, steps=steps, image_size=size, seed=0,
                               workers=workers, quiet=True, preview=False)
        overall = episodes * steps / (time.perf_counter() - t)
        cpu = episodes * steps / (time.process_time() - c)
        timing = json.loads((out / "dataset.json").read_text())["timing"]
    return timing["frames_per_s"], overall, cpu


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scene", default="static_button_distractors", choices=list(scenes.SCENES))
    ap.add_argument("--sizes", type=int, nargs="+", default=[64, 224])
    ap.add_argument("--workers", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--frames", type=int, default=2000, help="frames per measurement at 64 px (scaled by area)")
    ap.add_argument("--steps", type=int, default=50, help="steps per episode of the generator runs")
    ap.add_argument("--repeats", type=int, default=2, help="generator runs per cell (medians are reported)")
    args = ap.parse_args()

    load0 = os.getloadavg()
    rows = []
    gen1: dict[int, float] = {}
    for size in args.sizes:
        frames = max(200, int(args.frames * (64 / size) ** 2))
        for w in args.workers:
            frames_w = frames * w
            bares, gens, overalls, cpu_ratios = [bare_rate(args.scene, size, frames_w, w)], [], [], []
            for _ in range(args.repeats):
                gen, overall, gen_cpu = generator_rate(args.scene, size, frames_w, w, args.steps)
                gens.append(gen)
                overalls.append(overall)
                bares.append(bare_rate(args.scene, size, frames_w, w))
                if w == 1:
                    cpu_ratios.append(gen_cpu / bare_rate(args.scene, size, frames_w, w, cpu=True))
            bare, gen, overall = median(bares), median(gens), median(overalls)
            if w == 1:
                gen1[size] = gen
            scaling = f"{gen / gen1[size]:.2f}" if w > 1 and size in gen1 else "–"
            cpu_ratio = f"{median(cpu_ratios):.2f}" if cpu_ratios else "–"
            spread = f"{min(bares):.0f}–{max(bares):.0f}"
            rows.append(f"| {size} | {w} | {frames_w} | {bare:.0f} ({spread}) | {gen:.0f} ({min(gens):.0f}–"
                        f"{max(gens):.0f}) | {overall:.0f} | {gen / bare:.2f} | {cpu_ratio} | {scaling} | "
                        f"{os.getloadavg()[0]:.1f} |")
            print(rows[-1], file=sys.stderr, flush=True)
    print(f"\nscene `{args.scene}`, {os.cpu_count()} CPUs, {args.repeats} generator run(s) per row, load average at "
          f"start {load0[0]:.1f} / {load0[1]:.1f} / {load0[2]:.1f} (1 / 5 / 15 min)\n")
    print("| px | workers | frames | bare render fps, median (range) | generator fps, median (range) | overall fps "
          "| generator ÷ bare | same in CPU time | ÷ 1-worker generator | load (1 min) |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    print("\n".join(rows))
    print("\ngenerator fps: from 'all workers ready' to 'last frame in frames.npy' (no start-up, no final "
          "arrays.npz/dataset.json write); overall fps: wall time of generate_dataset() incl. both.")


if __name__ == "__main__":
    main()
