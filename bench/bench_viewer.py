"""viewer.html (srl/report/viewer.py): file size and load time in headless Chromium at the datasets' sizes.

    PYTHONPATH=. python bench/bench_viewer.py [--data <dataset folder>] [--sizes 60,5200,18750]

Each size is a synthetic representation of that many 64 px frames in sequences of the datasets' length (dataset
3: 26 x 200 = 5 200 frames, dataset 4: 75 x 250 = 18 750): ground truth on a random walk, the states a noisy
linear map of it. ``--data``: the frames are a real dataset's, cycled (JPEG size depends on the picture: the
rendered scenes are what matters); without it, synthetic frames (a square on a textured background). Load time:
``performance.now()`` when the page is ready (plotly drew both views, the frames decoded), from navigation, in a
fresh headless Chromium (software WebGL, SwiftShader); "hover + select": the page hovering and selecting a point
itself (``#selftest``). Needs /usr/bin/chromium (apt-get install -y chromium)."""

from __future__ import annotations

import argparse
import math
import tempfile
import time
from pathlib import Path

import numpy as np

from bench.browser import Chromium, open_viewer
from srl.report.viewer import write_viewer

SEQUENCES = {60: (4, 15), 1200: (20, 60), 5200: (26, 200), 18750: (75, 250)}


def representation(n: int, frames_from: np.ndarray | None, seed: int = 0):
    n_ep, steps = SEQUENCES.get(n, (max(1, math.ceil(n / 250)), min(n, 250)))
    rng = np.random.default_rng(seed)
    ep = np.repeat(np.arange(n_ep), steps)[:n]
    gt = np.cumsum(rng.normal(0, 0.02, (len(ep), 3)), axis=0).astype(np.float32)
    states = (gt @ rng.normal(size=(3, 3)) + rng.normal(0, 0.01, (len(ep), 3))).astype(np.float32)
    reward = rng.choice([-1.0, 0.0, 1.0], size=len(ep), p=[0.2, 0.7, 0.1]).astype(np.float32)
    if frames_from is not None:
        frames = frames_from[np.arange(len(ep)) % len(frames_from)]
    else:
        base = rng.integers(60, 200, (64, 64, 3)).astype(np.uint8)
        frames = np.repeat(base[None], len(ep), axis=0)
        pos = ((gt[:, :2] - gt[:, :2].min(0)) / np.ptp(gt[:, :2], axis=0).clip(1e-6) * 52).astype(int)
        for i, (x, y) in enumerate(pos):
            frames[i, y:y + 12, x:x + 12] = (220, 40, 40)
    return states, gt, reward, ep, frames


def plotly_baseline(out: Path) -> dict:
    """plotly alone: a page with plotly.js inlined and two scatter3d scenes of 60 points, nothing else; its
    ``performance.now()`` once drawn (what any plotly page with two 3-D views costs in this browser)."""
    import plotly.graph_objects as go
    from plotly.subplots import make_subplots

    fig = make_subplots(rows=1, cols=2, specs=[[{"type": "scene"}, {"type": "scene"}]])
    rng = np.random.default_rng(0)
    for col in (1, 2):
        xyz = rng.random((3, 60))
        fig.add_trace(go.Scatter3d(x=xyz[0], y=xyz[1], z=xyz[2], mode="markers"), row=1, col=col)
    path = out / "plotly-baseline.html"
    fig.write_html(path, include_plotlyjs=True, post_script="document.title = 'drawn ' + performance.now().toFixed(0);")
    with Chromium() as b:
        res = b.open(path.resolve().as_uri(), "document.title.indexOf('drawn') === 0 ? document.title : null")
    return {"ms": float(res["value"].split()[1]), "cpu_seconds": res["cpu_seconds"], "bytes": path.stat().st_size}


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--data", default=None, help="a dataset folder (sim.format) whose frames are cycled")
    p.add_argument("--sizes", default="60,5200,18750")
    p.add_argument("--out", default=None, help="keep the pages in this folder")
    args = p.parse_args(argv)
    frames_from = None
    if args.data:
        from sim.dataset_reader import load_dataset

        frames_from = np.asarray(load_dataset(args.data).frames)
    out = Path(args.out or tempfile.mkdtemp(prefix="bench-viewer-"))
    out.mkdir(parents=True, exist_ok=True)
    base = plotly_baseline(out)
    print("| frames | plotted | frames embedded | viewer.html | write | load (ready) | browser CPU to ready | "
          "hover + select |")
    print("|---|---|---|---|---|---|---|---|")
    for n in (int(s) for s in args.sizes.split(",")):
        states, gt, reward, ep, frames = representation(n, frames_from)
        info = {}
        t0 = time.perf_counter()
        path = write_viewer(out / f"viewer-{n}.html", states, gt, reward, ep, frames, val_mask=ep >= ep.max() * 0.8,
                            title=f"bench {n}", info=info)
        write_s = time.perf_counter() - t0
        res = open_viewer(path)
        if res["state"] != "ready" or res["errors"]:
            raise SystemExit(f"{path}: {res}")
        print(f"| {n} | {info['plotted']} | {info['embedded_frames']} (every {info['thumb_stride']}) | "
              f"{path.stat().st_size / 1e6:.1f} MB | {write_s:.1f} s | {res['load_ms'] / 1000:.2f} s "
              f"(plotly.js {res['marks']['plotly.js'] / 1000:.2f} s, figure {res['marks']['figure'] / 1000:.2f} s) | "
              f"{res['cpu_seconds']:.2f} s | "
              f"{res['selftest_ms']:.0f} ms |")
    print(f"| plotly alone (2 scatter3d scenes, 60 points) | | | {base['bytes'] / 1e6:.1f} MB | | "
          f"{base['ms'] / 1000:.2f} s | {base['cpu_seconds']:.2f} s | |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
