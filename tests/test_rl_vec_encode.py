"""``encode=main`` (the frames of the whole vector encoded as one batch in the main process, srl/rl/vec_encode.py)
gives the observations of ``encode=worker`` (each env encodes its own frame): same encoder, same frames, same
seeds -- across episode ends too (the terminal observations PPO bootstraps from)."""

from __future__ import annotations

import numpy as np
import pytest

from srl.rl.envs import make_vec_env

SPEC = {"scene": "static_button_distractors", "image_size": 64, "max_steps": 5, "success": "end", "obs": "random",
        "state_dim": 3, "random": {"backbone": "cnn", "state_dim": 3, "seed": 4}, "threads": 1}


@pytest.mark.parametrize("kind", ["dummy", "subproc"])
def test_main_and_worker_encoding_give_the_same_observations(kind):
    worker = make_vec_env(SPEC, 2, seed=7, kind="dummy", encode="worker")
    main = make_vec_env(SPEC, 2, seed=7, kind=kind, encode="main")
    try:
        assert type(main).__name__ == "VecEncode" and type(worker).__name__ == "VecMonitor"
        assert main.observation_space == worker.observation_space
        a, b = worker.reset(), main.reset()
        assert a.shape == b.shape == (2, 3) and b.dtype == np.float32
        np.testing.assert_allclose(a, b, rtol=1e-5, atol=1e-5)
        rng, ended = np.random.default_rng(0), 0
        for _ in range(11):  # two episode ends per env
            actions = rng.integers(26, size=2)
            a, ra, da, ia = worker.step(actions)
            b, rb, db, ib = main.step(actions)
            np.testing.assert_allclose(a, b, rtol=1e-5, atol=1e-5)
            assert (ra == rb).all() and (da == db).all()
            for x, y in zip(ia, ib, strict=True):
                assert ("terminal_observation" in x) == ("terminal_observation" in y)
                if "terminal_observation" in x:
                    ended += 1
                    assert y["terminal_observation"].shape == (3,)
                    np.testing.assert_allclose(x["terminal_observation"], y["terminal_observation"], rtol=1e-5,
                                               atol=1e-5)
                    assert x["episode"]["r"] == y["episode"]["r"]
        assert ended == 4
        assert not np.allclose(a[0], a[1])  # the two envs differ: the comparison is not trivial
    finally:
        worker.close(), main.close()


def test_pixels_and_ground_truth_ignore_encode():
    for obs in ("pixels", "ground_truth"):
        venv = make_vec_env({**SPEC, "obs": obs}, 1, seed=0, kind="dummy", encode="main")
        assert type(venv).__name__ == "VecMonitor"
        venv.close()
    with pytest.raises(ValueError, match="^encode"):
        make_vec_env(SPEC, 1, seed=0, kind="dummy", encode="gpu")


@pytest.mark.slow  # ~35-80 s: three vector envs of subprocesses; the encodings' equality stays fast
def test_throughput_cli_compares_the_three_vectors():
    """``python -m srl.rl.throughput --vec 2`` (an entry point: run, not imported) reports bare, worker and main."""
    import json
    import os
    import subprocess
    import sys
    from pathlib import Path

    root = Path(__file__).resolve().parent.parent
    p = subprocess.run([sys.executable, "-m", "srl.rl.throughput", "--vec", "2", "--steps", "5", "--rounds", "2"],
                       cwd=root, capture_output=True, text=True, timeout=300,
                       env=dict(os.environ, PYTHONPATH=str(root)))
    assert p.returncode == 0, p.stderr[-2000:]
    out = json.loads(p.stdout.strip().splitlines()[-1])
    assert out["n_envs"] == 2 and out["rounds"] == 2
    for k in ("bare", "worker", "main"):
        assert out[f"{k}_steps_per_s"] > 0
    for k in ("worker", "main"):
        assert len(out[f"{k}_ratios"]) == 2 and out[f"{k}_ratio_median"] > 0
