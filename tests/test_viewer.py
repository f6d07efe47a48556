"""viewer.html (srl/report/viewer.py): the page's content from arrays, and the page itself in a real headless Chromium
(no script error, it draws, the hovered frame is shown, nothing is fetched from the network)."""

from __future__ import annotations

import base64
import json
import re
from pathlib import Path

import numpy as np
import pytest

from bench.browser import CHROMIUM, open_viewer
from srl.metrics.scores import knn_indices
from srl.report.viewer import project, subsample, viewer_html, write_viewer

needs_chromium = pytest.mark.skipif(not Path(CHROMIUM).exists(),
                                    reason=f"{CHROMIUM} is absent: install it with apt-get install -y chromium")


def tiny_representation(n_ep: int = 4, steps: int = 15, d: int = 3, seed: int = 0):
    """A synthetic representation: ground truth on a random walk, states a noisy linear map of it, frames of a
    coloured square at the ground-truth position."""
    rng = np.random.default_rng(seed)
    ep = np.repeat(np.arange(n_ep), steps)
    step = np.tile(np.arange(steps), n_ep)
    gt = np.cumsum(rng.normal(0, 0.1, (len(ep), 3)), axis=0).astype(np.float32)
    states = (gt @ rng.normal(size=(3, d)) + rng.normal(0, 0.02, (len(ep), d))).astype(np.float32)
    reward = rng.choice([-1.0, 0.0, 1.0], size=len(ep), p=[0.2, 0.6, 0.2]).astype(np.float32)
    frames = np.full((len(ep), 32, 32, 3), 230, np.uint8)
    for i, (x, y) in enumerate(((gt[:, :2] - gt[:, :2].min(0)) / np.ptp(gt[:, :2], axis=0) * 24).astype(int)):
        frames[i, y:y + 8, x:x + 8] = (200, 40 + 10 * ep[i], 40)
    return states, gt, reward, ep, step, frames


def page_data(page: str) -> dict:
    return json.loads(re.search(r'<script type="application/json" id="viewer-data">(.*?)</script>', page, re.S)
                      .group(1).replace("<\\/", "</"))


def b64(s: str, dtype) -> np.ndarray:
    return np.frombuffer(base64.b64decode(s), dtype=dtype)


def test_subsample_keeps_every_kth_frame_of_each_sequence():
    ep = np.repeat([0, 1, 2], [10, 7, 3])
    idx, stride = subsample(ep, 8)
    assert stride == 3  # ceil(20 / 8)
    assert idx.tolist() == [0, 3, 6, 9, 10, 13, 16, 17]  # each sequence from its first frame
    assert subsample(ep, 100)[1] == 1 and len(subsample(ep, 100)[0]) == 20


def test_project_says_what_it_shows():
    x = np.random.default_rng(0).normal(size=(50, 6)) * [5, 1, 1, 0.1, 0.1, 0.1]
    coords, what, axes = project(x)
    assert coords.shape == (50, 3) and what.startswith("PCA of the 6-D states") and "% of the variance" in what
    assert axes == ["PC1", "PC2", "PC3"]
    assert project(x, "first")[1] == "the first 3 of 6 dimensions"
    assert project(x[:, :2])[0].shape == (50, 2)


def test_page_is_self_contained_and_carries_the_neighbours():
    states, gt, reward, ep, step, frames = tiny_representation()
    info = {}
    page = viewer_html(states, gt, reward, ep, frames, step=step, val_mask=ep == 3, k=4, title="tiny",
                       gt_names=["x", "y", "z"], info=info)
    assert not re.search(r"<script[^>]+src=|<link[^>]+href=|<img[^>]+src=\"http", page)  # nothing to fetch
    assert "Plotly.newPlot" in page and len(page) > 4_000_000  # plotly.js inlined
    d = page_data(page)
    assert d["n"] == len(ep) and d["k"] == 4 and d["gt_names"] == ["x", "y", "z"]
    nn = b64(d["nn"], np.int32).reshape(-1, 4)
    np.testing.assert_array_equal(nn, knn_indices(states, k=4))  # the metric's neighbours
    sq = b64(d["sq"], np.float32).reshape(-1, 4)
    np.testing.assert_allclose(sq, ((gt[nn] - gt[:, None]) ** 2).sum(-1), rtol=1e-5)
    assert d["knn_mse"] == pytest.approx(float(sq.mean()), rel=1e-5)
    assert info["plotted"] == info["embedded_frames"] == len(ep) and "all 60 frames plotted" in page


def test_page_subsamples_points_and_frames_with_the_stated_rule():
    states, gt, reward, ep, step, frames = tiny_representation(d=5)
    info = {}
    page = viewer_html(states, gt, reward, ep, frames, step=step, max_points=30, max_thumbs=10, info=info)
    d = page_data(page)
    assert info["point_stride"] == 2 and d["n"] == 32 and info["thumb_stride"] == 4  # ceil(60/30), ceil(32/10)
    assert "every 2nd frame of each sequence" in page and "PCA of the 5-D states" in page
    idx = b64(d["index"], np.int32)
    assert (step[idx] % 2 == 0).all()
    thumb_of, thumb_index = b64(d["thumb_of"], np.int32), b64(d["thumb_index"], np.int32)
    shown = thumb_index[thumb_of]  # each point shows the nearest embedded frame of its own sequence
    assert (ep[shown] == ep[idx]).all()
    np.testing.assert_array_equal(step[shown], np.tile([0, 0, 0, 8, 8, 8, 8, 8], 4))  # steps 0..14 (even); 0, 8 kept


def _not_blank(png: Path) -> tuple[float, int]:
    from PIL import Image

    img = np.asarray(Image.open(png).convert("RGB")).reshape(-1, 3)
    non_white = float((img.min(axis=1) < 235).mean())
    return non_white, len(np.unique(img // 16, axis=0))


@needs_chromium
@pytest.mark.parametrize("d", [3, 2])
def test_viewer_opens_in_headless_chromium(d, tmp_path):
    states, gt, reward, ep, step, frames = tiny_representation(d=d)
    path = write_viewer(tmp_path / "viewer.html", states, gt if d == 3 else gt[:, :2], reward, ep, frames, step=step,
                        val_mask=ep == 3, title=f"tiny {d}-D")
    res = open_viewer(path, screenshot=tmp_path / "shot.png")
    assert res["state"] == "ready", res
    assert res["errors"] == [] and res["remote_requests"] == []  # no script error; offline: nothing fetched
    r, g, b, a = map(int, res["frame_pixel"].split(","))
    assert a == 255 and (r, g, b) != (0, 0, 0)  # the hovered point's frame was drawn
    non_white, colours = _not_blank(Path(res["screenshot"]))
    assert non_white > 0.05 and colours > 20, (non_white, colours)


def test_results_md_links_each_jobs_viewer(tmp_path):
    """srl-collect: results.md has a relative link to every job's viewer.html (none for a job without one)."""
    import yaml

    from sweeps.collect import collect

    sweep = tmp_path / "sweep"
    cols = [{"column": "ground_truth", "paper": "ground_truth"}, {"column": "priors5_freeze3", "paper": "priors5"}]
    sweep.mkdir()
    (sweep / "sweep.json").write_text(json.dumps({"name": "t", "table": 2, "dataset": "d", "profile": "cpu",
                                                  "columns": cols, "seeds": [0]}))
    for name, col in (("0_gt", "ground_truth"), ("1_p5", "priors5_freeze3")):
        d = sweep / name
        (d / ".hydra").mkdir(parents=True)
        (d / ".hydra" / "overrides.yaml").write_text(yaml.safe_dump([f"experiment=cols/{col}", "seed=0"]))
        (d / "metrics.json").write_text(json.dumps({"status": "ok", "val": {"knn_mse": 0.5}, "all": {}}))
    (sweep / "1_p5" / "viewer.html").write_text("<html></html>")
    collect(sweep, draw=False)
    viewers = (sweep / "results.md").read_text().split("## Viewers")[1].split("##")[0]
    assert "- priors5_freeze3, seed 0: [viewer.html](1_p5/viewer.html)" in viewers and "ground_truth" not in viewers
    collect(sweep, draw=False, out_dir=tmp_path / "elsewhere")  # collected elsewhere: the link still resolves
    assert "(../sweep/1_p5/viewer.html)" in (tmp_path / "elsewhere" / "results.md").read_text()
