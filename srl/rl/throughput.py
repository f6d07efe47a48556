"""Environment steps/s with the frozen encoder in the loop vs the bare scene (rendering) steps/s.

    python -m srl.rl.throughput [--env static_button_distractors] [--run RUN_FOLDER] [--steps 200] [--rounds 5]
    python -m srl.rl.throughput --vec 2 [...]     # the job's vector: bare vs encode=worker vs encode=main vs the
                                                  # ground-truth obs (which renders nothing)

One process, one torch thread, random actions. The two variants alternate in ``--rounds`` blocks of
``--steps`` steps (so that load from other processes hits both alike); the medians and their ratio are
printed as one JSON line. Without ``--run`` the encoder is a random small CNN (the same architecture and cost
as the default learned encoders). An entry point: nothing imports it.
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np
import torch

from sim.scenes import make_env
from srl.backbones import default_backbone
from srl.rl.encoders import load_learned, random_encoder
from srl.rl.envs import make_vec_env
from srl.rl.observations import EncoderObservation


def _rate(env, steps: int, rng) -> float:
    env.reset(seed=int(rng.integers(1 << 30)))
    n = env.action_space.n if hasattr(env.action_space, "n") else None
    t = time.perf_counter()
    for _ in range(steps):
        env.step(int(rng.integers(n)) if n else env.action_space.sample())
    return steps / (time.perf_counter() - t)


def measure(scene: str, run: str | None, steps: int, rounds: int, image_size: int = 64, seed: int = 100) -> dict:
    torch.set_num_threads(1)
    bare = make_env(scene, image_size=image_size)
    encoder = load_learned(run) if run else random_encoder(None, bare.state_dim, image_size, seed)
    wrapped = EncoderObservation(make_env(scene, image_size=image_size), encoder)
    rng = np.random.default_rng(seed)
    _rate(bare, 10, rng), _rate(wrapped, 10, rng)  # warm-up
    a, b = [], []
    for _ in range(rounds):
        a.append(_rate(bare, steps, rng))
        b.append(_rate(wrapped, steps, rng))
    bare.close(), wrapped.close()
    ratios = [y / x for x, y in zip(a, b, strict=True)]
    return {"scene": scene, "encoder": run or "random cnn", "image_size": image_size, "steps": steps,
            "rounds": rounds, "bare_steps_per_s": float(np.median(a)), "encoder_steps_per_s": float(np.median(b)),
            "ratio_median": float(np.median(ratios)), "ratios": [round(r, 3) for r in ratios]}


def _vec_rate(venv, steps: int, rng) -> float:
    venv.reset()
    t = time.perf_counter()
    space = venv.action_space
    for _ in range(steps):
        venv.step(rng.integers(space.n, size=venv.num_envs) if hasattr(space, "n")
                  else np.stack([space.sample() for _ in range(venv.num_envs)]))
    return steps * venv.num_envs / (time.perf_counter() - t)


def measure_vec(scene: str, run: str | None, steps: int, rounds: int, n_envs: int = 2, image_size: int = 64,
                seed: int = 100, max_steps: int = 90) -> dict:
    """The RL job's own vectorised envs (``SubprocVecEnv``, ``n_envs`` workers, one torch thread each and in
    this process): bare (obs=pixels: render only) against the encoder in each worker (``encode=worker``) and
    in this process, one batch per step (``encode=main``); env steps/s of the whole vector, rounds alternating."""
    torch.set_num_threads(1)
    scene_env = make_env(scene, image_size=image_size)
    dim = int(scene_env.state_dim)
    scene_env.close()
    spec = {"scene": scene, "image_size": image_size, "max_steps": max_steps, "success": "end", "state_dim": dim,
            "threads": 1}
    if run:
        spec.update(obs="learned", run=str(run))
    else:
        spec.update(obs="random", random={"backbone": default_backbone(), "state_dim": dim, "seed": seed})
    variants = {"bare": make_vec_env({**spec, "obs": "pixels"}, n_envs, seed),
                "worker": make_vec_env(spec, n_envs, seed, encode="worker"),
                "main": make_vec_env(spec, n_envs, seed, encode="main"),
                "ground_truth": make_vec_env({**spec, "obs": "ground_truth"}, n_envs, seed)}
    rng = np.random.default_rng(seed)
    rates: dict = {k: [] for k in variants}
    try:
        for v in variants.values():
            _vec_rate(v, 10, rng)  # warm-up
        for _ in range(rounds):
            for k, v in variants.items():
                rates[k].append(_vec_rate(v, steps, rng))
    finally:
        for v in variants.values():
            v.close()
    out = {"scene": scene, "encoder": run or "random cnn", "image_size": image_size, "n_envs": n_envs,
           "steps": steps, "rounds": rounds, **{f"{k}_steps_per_s": float(np.median(r)) for k, r in rates.items()}}
    for k in ("worker", "main", "ground_truth"):
        ratios = [y / x for x, y in zip(rates["bare"], rates[k], strict=True)]
        out[f"{k}_ratio_median"], out[f"{k}_ratios"] = float(np.median(ratios)), [round(r, 3) for r in ratios]
    return out


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python -m srl.rl.throughput", description=__doc__.split("\n\n")[0])
    p.add_argument("--env", default="static_button_distractors", help="scene name (sim.scenes.SCENES)")
    p.add_argument("--run", default=None, help="srl-train run folder whose encoder to use (default: random CNN)")
    p.add_argument("--steps", type=int, default=200)
    p.add_argument("--rounds", type=int, default=5)
    p.add_argument("--image-size", type=int, default=64)
    p.add_argument("--vec", type=int, default=0, metavar="N",
                   help="N > 0: N SubprocVecEnv workers, bare vs encode=worker vs encode=main (vector steps/s)")
    args = p.parse_args(argv)
    if args.vec > 0:
        print(json.dumps(measure_vec(args.env, args.run, args.steps, args.rounds, args.vec, args.image_size)))
    else:
        print(json.dumps(measure(args.env, args.run, args.steps, args.rounds, args.image_size)))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
