"""viewer.html (srl/report/viewer.py): file size and load time in headless Chromium at the datasets' sizes.

    PYTHONPATH=. python bench/bench_viewer.py [--data <dataset folder>] [--sizes 60,5200,18750] [--repeat 5]

Each size is a synthetic representation of that many 64 px frames in sequences of the datasets' length (dataset 3:
26 x 200 = 5 200 frames, dataset 4: 75 x 250 = 18 750): ground truth on a random walk, the states a noisy linear map
of it. ``--data``: the frames are a real dataset's, cycled (JPEG size depends on the picture: the rendered scenes
are what matters); without it, synthetic frames (a square on a textured background). Load time:
``performance.now()`` when the page is ready (both views drawn on their canvases, the frames decoded), from
navigation, in a fresh headless Chromium; "hover + select": the page hovering and selecting a point itself, the
marks drawn (``#selftest``); "one redraw": both views drawn anew, as each step of an orbit drag; "one traversal
step": moving a slider, the decoded (when there is a decoder) and the nearest frame and the cursor redrawn. Each
page is written without and with a decoder (an untrained 64 px ConvDecoder of state_dim 3: the weights of a table-3
autoencoder's or VAE's). Every page is loaded ``--repeat`` times, interleaved with three baselines loaded in the
same rounds: an empty page (the status element set ready by an inline script: what any local page costs this
browser, from navigation to its first script; the browser's own process start-up is in no column: every time here is
from navigation), plotly.js's gl3d bundle alone (the viewer's library until issue 40, kept in ``bench/assets/`` for
this row) and the full plotly.min.js alone (the viewer's library before that; plotly.py's copy, skipped with a note
when plotly is not installed), each plotly page with two scatter3d scenes of 60 points and nothing else (software
WebGL, SwiftShader); the medians are printed with their ratio to the gl3d bundle alone and to the empty page. Needs
/usr/bin/chromium (apt-get install -y chromium)."""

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

from bench.browser import VIEWER_READY, Chromium, open_viewer
from srl.report.viewer import write_viewer

SEQUENCES = {60: (4, 15), 1200: (20, 60), 5200: (26, 200), 18750: (75, 250)}
GL3D = Path(__file__).resolve().parent / "assets" / "plotly-gl3d.min.js"  # plotly.js 4.1.1's gl3d bundle (MIT)
GL3D_ROW, EMPTY_ROW = "plotly.js gl3d bundle alone (the viewer's library until #40)", "an empty page"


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


def empty_page(out: Path) -> Path:
    """A page with the viewer's status element and nothing else, set ready by an inline script: what a fresh
    browser takes to show any local page, the floor under every row."""
    path = out / "empty.html"
    path.write_text("<!DOCTYPE html><html><head><meta charset='utf-8'></head><body>"
                    "<span id='viewer-status' data-state='loading'></span><div id='viewer-legend'></div><script>"
                    "var s = document.getElementById('viewer-status'); s.setAttribute('data-load-ms', "
                    "performance.now().toFixed(0)); s.setAttribute('data-state', 'ready');</script></body></html>",
                    encoding="utf-8")
    return path


def load_alone(path: Path) -> dict:
    with Chromium() as b:
        if path.name == "empty.html":
            res = b.open(path.resolve().as_uri(), VIEWER_READY)
            if not res["value"] or res["value"]["state"] != "ready":
                raise SystemExit(f"{path}: not ready: {res}")
            return {"ms": float(res["value"]["load_ms"]), "cpu_seconds": res["cpu_seconds"]}
        res = b.open(path.resolve().as_uri(), "document.title.indexOf('drawn') === 0 ? document.title : null")
    if not res["value"]:
        raise SystemExit(f"{path}: not drawn: {res}")
    return {"ms": float(res["value"].split()[1]), "cpu_seconds": res["cpu_seconds"]}


def baselines(out: Path) -> dict[str, Path]:
    """The pages each viewer load is set beside (module docstring); the full plotly.min.js only where plotly.py
    is installed (it is no dependency of the project since issue 40)."""
    alone = {EMPTY_ROW: empty_page(out), GL3D_ROW: bundle_alone(out, GL3D.read_text(encoding="utf-8"), "gl3d-alone")}
    try:
        from plotly.offline import get_plotlyjs  # lazy: plotly, optional (the bench's baseline row only)
    except ImportError:
        print("(plotly is not installed: the row 'full plotly.min.js alone' is skipped)")
    else:
        alone["full plotly.min.js alone (the viewer's library before #40)"] = bundle_alone(out, get_plotlyjs(),
                                                                                            "full-alone")
    return alone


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
    alone = baselines(out)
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
    print("| frames | decoder | plotted | frames embedded | viewer.html | frames (JPEG) | arrays | "
          "of which decoder (raw int8 + scales) | the rest | write |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for n, dec, info, write_s in weights:
        b = info["bytes"]
        print(f"| {n} | {'yes' if dec else 'no'} | {info['plotted']} | {info['embedded_frames']} "
              f"(every {info['thumb_stride']}) | {b['page'] / 1e6:.2f} | "
              f"{b['frames (JPEG, base64)'] / 1e6:.2f} | {b['arrays (gzip, base64)'] / 1e6:.2f} | "
              f"{b['decoder weights (raw, in the arrays)'] / 1e6:.2f} | "
              f"{b['the rest (script, HTML, view descriptions)'] / 1e6:.3f} | {write_s:.1f} s |")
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
    base = statistics.median(r["ms"] for r in loads[GL3D_ROW])
    empty = statistics.median(r["ms"] for r in loads[EMPTY_ROW])
    print(f"\nLoad, median of {args.repeat} (fresh headless Chromium each; ready = performance.now() from "
          "navigation):\n")
    print("| page | ready (median; min-max) | / gl3d bundle alone | / empty page | arrays unzipped | views drawn | "
          "browser CPU to ready | hover + select | one redraw (orbit step) | one traversal step |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for name, rs in loads.items():
        ms = [r["ms"] for r in rs]
        med = statistics.median(ms)
        cpu = statistics.median(r["cpu_seconds"] for r in rs)
        row = (f"| {name} | {med / 1000:.2f} s ({min(ms) / 1000:.2f}-{max(ms) / 1000:.2f}) | {med / base:.2f} | "
               f"{med / max(empty, 1):.2f} |")
        if name in extra:
            ex = extra[name]
            mark = {key: statistics.median(r["marks"][key] for r in ex) / 1000 for key in ("arrays", "figure")}
            tv = statistics.median(r["traverse"]["ms"] for r in ex)
            row += (f" {mark['arrays']:.2f} s | {mark['figure']:.2f} s | {cpu:.2f} s | "
                    f"{statistics.median(r['selftest_ms'] for r in ex):.0f} ms | "
                    f"{statistics.median(r['redraw_ms'] for r in ex):.0f} ms | {tv:.0f} ms |")
        else:
            row += f" | | {cpu:.2f} s | | | |"
        print(row)
    print(f"\n(load average at the end: {', '.join(f'{v:.2f}' for v in os.getloadavg())})")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
