"""viewer.html (srl/report/viewer.py): file size and load time in headless Chromium at the datasets' sizes.

    PYTHONPATH=. python bench/bench_viewer.py [--data <dataset folder>] [--sizes 60,5200,18750] [--repeat 5]

Each size is a synthetic representation of that many 64 px frames in sequences of the datasets' length (dataset
3: 26 x 200 = 5 200 frames, dataset 4: 75 x 250 = 18 750): ground truth on a random walk, the states a noisy
linear map of it. ``--data``: the frames are a real dataset's, cycled (JPEG size depends on the picture: the
rendered scenes are what matters); without it, synthetic frames (a square on a textured background). Load time:
``performance.now()`` when the page is ready (plotly drew both views, the frames decoded), from navigation, in a
fresh headless Chromium (software WebGL, SwiftShader); "hover + select": the page hovering and selecting a point
itself (``#selftest``); "one traversal step": moving a slider, the decoded (when there is a decoder) and the nearest
frame redrawn. Each page is written without and with a decoder (an untrained 64 px ConvDecoder of state_dim 3: the
weights of a table-3 autoencoder's or VAE's). Every page is loaded ``--repeat`` times, interleaved with two baselines
loaded in the same rounds: the vendored gl3d bundle alone and the full plotly.min.js alone (each with two scatter3d
scenes of 60 points); the medians are printed with their ratio to the gl3d bundle alone. Needs /usr/bin/chromium
(apt-get install -y chromium)."""

from __future__ import annotations

import argparse
import json
import math
import os
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np

from bench.browser import Chromium, open_viewer
from srl.report.viewer import PLOTLY_JS, write_viewer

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


def bundle_alone(out: Path, bundle: str, name: str) -> Path:
    """A page with plotly.js ``bundle`` inlined (plain text) and two scatter3d scenes of 60 points, nothing else:
    what any plotly page with two 3-D views costs in this browser, the baseline each viewer load is set beside."""
    rng = np.random.default_rng(0)
    traces = [{"type": "scatter3d", "mode": "markers", "x": rng.random(60).tolist(), "y": rng.random(60).tolist(),
               "z": rng.random(60).tolist(), "scene": scene} for scene in ("scene", "scene2")]
    layout = {"scene": {"domain": {"x": [0, 0.48]}}, "scene2": {"domain": {"x": [0.52, 1]}}}
    path = out / f"{name}.html"
    path.write_text("<!DOCTYPE html><html><head><meta charset='utf-8'></head><body><div id='p' style='height:90vh'>"
                    "</div><script>" + bundle.replace("</script", "<\\/script") + "</script><script>"
                    f"Plotly.newPlot('p', {json.dumps(traces)}, {json.dumps(layout)}).then(function () {{"
                    "document.title = 'drawn ' + performance.now().toFixed(0); });</script></body></html>",
                    encoding="utf-8")
    return path


def load_alone(path: Path) -> dict:
    with Chromium() as b:
        res = b.open(path.resolve().as_uri(), "document.title.indexOf('drawn') === 0 ? document.title : null")
    if not res["value"]:
        raise SystemExit(f"{path}: not drawn: {res}")
    return {"ms": float(res["value"].split()[1]), "cpu_seconds": res["cpu_seconds"]}


def random_decoder(seed: int = 0):
    """The export of an untrained ConvDecoder (state_dim 3, 64 px; batch-norm statistics as initialised): the size
    and the speed of a table-3 autoencoder's or VAE's decoder, whose weights are the same shapes."""
    import torch

    from srl.priors.decoder import ConvDecoder
    from srl.report.decoder_export import export_decoder

    torch.manual_seed(seed)
    return export_decoder(ConvDecoder(3, 64).eval())


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--data", default=None, help="a dataset folder (sim.format) whose frames are cycled")
    p.add_argument("--sizes", default="60,5200,18750")
    p.add_argument("--repeat", type=int, default=5, help="loads of each page (fresh browser each); the median")
    p.add_argument("--out", default=None, help="keep the pages in this folder")
    args = p.parse_args(argv)
    frames_from = None
    if args.data:
        from sim.dataset_reader import load_dataset

        frames_from = np.asarray(load_dataset(args.data).frames)
    out = Path(args.out or tempfile.mkdtemp(prefix="bench-viewer-"))
    out.mkdir(parents=True, exist_ok=True)
    from plotly.offline import get_plotlyjs

    alone = {"gl3d bundle alone (the viewer's)": bundle_alone(out, PLOTLY_JS.read_text(encoding="utf-8"), "gl3d-alone"),
             "full plotly.min.js alone (the viewer before #40)": bundle_alone(out, get_plotlyjs(), "full-alone")}
    pages, weights = {}, []
    decoder = random_decoder()
    for n in (int(s) for s in args.sizes.split(",")):
        states, gt, reward, ep, frames = representation(n, frames_from)
        for dec in (None, decoder):
            info = {}
            t0 = time.perf_counter()
            name = f"viewer-{n}" + ("-decoder" if dec else "")
            path = write_viewer(out / f"{name}.html", states, gt, reward, ep, frames, val_mask=ep >= ep.max() * 0.8,
                                title=f"bench {n}", info=info, decoder=dec,
                                reward_meaning={"-1": "out", "0": "elsewhere", "1": "on the button"})
            write_s = time.perf_counter() - t0
            pages[name] = path
            weights.append((n, dec is not None, info, write_s))
    print("Weights (MB; base64 where inlined):\n")
    print("| frames | decoder | plotted | frames embedded | viewer.html | plotly.js | frames (JPEG) | arrays | "
          "of which decoder (raw int8 + scales) | the rest | write |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for n, dec, info, write_s in weights:
        b = info["bytes"]
        print(f"| {n} | {'yes' if dec else 'no'} | {info['plotted']} | {info['embedded_frames']} "
              f"(every {info['thumb_stride']}) | {b['page'] / 1e6:.2f} | {b['plotly.js (gzip, base64)'] / 1e6:.2f} | "
              f"{b['frames (JPEG, base64)'] / 1e6:.2f} | {b['arrays (gzip, base64)'] / 1e6:.2f} | "
              f"{b['decoder weights (raw, in the arrays)'] / 1e6:.2f} | "
              f"{b['the rest (figure layout, script, HTML)'] / 1e6:.3f} | {write_s:.1f} s |")
    loads = {name: [] for name in [*alone, *pages]}
    extra = {name: [] for name in pages}
    for _ in range(args.repeat):  # interleaved: each round loads every page once, the baselines first
        for name, path in alone.items():
            loads[name].append(load_alone(path))
        for name, path in pages.items():
            res = open_viewer(path)
            if res["state"] != "ready" or res["errors"]:
                raise SystemExit(f"{path}: {res}")
            loads[name].append({"ms": res["load_ms"], "cpu_seconds": res["cpu_seconds"]})
            extra[name].append(res)
    base = statistics.median(r["ms"] for r in loads["gl3d bundle alone (the viewer's)"])
    print(f"\nLoad, median of {args.repeat} (fresh headless Chromium each; ready = performance.now() from "
          "navigation):\n")
    print("| page | ready (median; min-max) | / gl3d bundle alone | plotly.js parsed | figure drawn | "
          "browser CPU to ready | hover + select | one traversal step |")
    print("|---|---|---|---|---|---|---|---|")
    for name, rs in loads.items():
        ms = [r["ms"] for r in rs]
        med = statistics.median(ms)
        cpu = statistics.median(r["cpu_seconds"] for r in rs)
        row = f"| {name} | {med / 1000:.2f} s ({min(ms) / 1000:.2f}-{max(ms) / 1000:.2f}) | {med / base:.2f} |"
        if name in extra:
            ex = extra[name]
            mark = {key: statistics.median(r["marks"][key] for r in ex) / 1000 for key in ("plotly.js", "figure")}
            tv = statistics.median(r["traverse"]["ms"] for r in ex)
            row += (f" {mark['plotly.js']:.2f} s | {mark['figure']:.2f} s | {cpu:.2f} s | "
                    f"{statistics.median(r['selftest_ms'] for r in ex):.0f} ms | {tv:.0f} ms |")
        else:
            row += f" | | {cpu:.2f} s | | |"
        print(row)
    print(f"\n(load average at the end: {', '.join(f'{v:.2f}' for v in os.getloadavg())})")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
