"""viewer.html (srl/report/viewer.py): the page's content from arrays, and the page itself in a real headless Chromium
(no script error, it draws, the hovered frame is shown, nothing is fetched from the network, the traversal's sliders
change the decoded and the nearest frame); the decoder's export (srl/report/decoder_export.py) against the decoder;
srl-viewer on real tiny runs (a run folder, a sweep folder's viewers.html)."""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest

from bench.browser import CHROMIUM, VIEWER_READY, Chromium, open_viewer
from srl.metrics.scores import knn_indices
from srl.report.viewer import project, read_page, subsample, viewer_html, write_viewer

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
    assert "plotly" not in page.lower() and 'getContext("webgl' not in page  # no library, no WebGL: canvas 2D
    assert len(page) < 300_000 and info["bytes"]["page"] == len(page)  # a tiny run: ~0.2 MB, frames most of it
    d, a = read_page(page)
    assert d["n"] == len(ep) and d["k"] == 4 and d["gt_names"] == ["x", "y", "z"]
    assert [(v["dims"], v["axes"]) for v in d["views"]] == [(3, ["s1", "s2", "s3"]), (3, ["x", "y", "z"])]
    assert d["views"][1]["title"] == "ground truth" and d["views"][0]["title"].startswith("learned states")
    nn = a["nn"].reshape(-1, 4).astype(np.int64)
    np.testing.assert_array_equal(nn, knn_indices(states, k=4))  # the metric's neighbours
    sq = ((gt[nn] - gt[:, None]) ** 2).sum(-1)
    assert d["knn_mse"] == pytest.approx(float(sq.mean()), rel=1e-5)
    np.testing.assert_array_equal(a["states"].reshape(-1, 3), states)  # the traversal's states; no decoder given
    assert d["traverse"]["decoder"] is None and d["traverse"]["lo"] == pytest.approx(states.min(0).tolist())
    assert info["plotted"] == info["embedded_frames"] == len(ep) and "all 60 frames plotted" in page


def test_page_subsamples_points_and_frames_with_the_stated_rule():
    states, gt, reward, ep, step, frames = tiny_representation(d=5)
    info = {}
    page = viewer_html(states, gt, reward, ep, frames, step=step, max_points=30, max_thumbs=10, info=info)
    d, a = read_page(page)
    assert info["point_stride"] == 2 and d["n"] == 32 and info["thumb_stride"] == 4  # ceil(60/30), ceil(32/10)
    assert "every 2nd frame of each sequence" in page and "PCA of the 5-D states" in page
    idx = a["index"]
    assert (step[idx] % 2 == 0).all()
    thumb_of, thumb_index = a["thumb_of"], a["thumb_index"]
    shown = thumb_index[thumb_of]  # each point shows the nearest embedded frame of its own sequence
    assert (ep[shown] == ep[idx]).all()
    np.testing.assert_array_equal(step[shown], np.tile([0, 0, 0, 8, 8, 8, 8, 8], 4))  # steps 0..14 (even); 0, 8 kept


def _not_blank(png: Path) -> tuple[float, int]:
    from PIL import Image

    img = np.asarray(Image.open(png).convert("RGB")).reshape(-1, 3)
    non_white = float((img.min(axis=1) < 235).mean())
    return non_white, len(np.unique(img // 16, axis=0))


@needs_chromium
@pytest.mark.parametrize("d", [3, pytest.param(2, marks=pytest.mark.slow)])  # 2-D: make test-slow (suite time)
def test_viewer_opens_in_headless_chromium(d, tmp_path):
    states, gt, reward, ep, step, frames = tiny_representation(d=d)
    path = write_viewer(tmp_path / "viewer.html", states, gt if d == 3 else gt[:, :2], reward, ep, frames, step=step,
                        val_mask=ep == 3, title=f"tiny {d}-D", reward_meaning={"1": "on the button", "0": "elsewhere",
                                                                                "-1": "off the table"})
    res = open_viewer(path, screenshot=tmp_path / "shot.png")
    assert res["state"] == "ready", res
    assert res["errors"] == [] and res["remote_requests"] == []  # no script error; offline: nothing fetched
    r, g, b, a = map(int, res["frame_pixel"].split(","))
    assert a == 255 and (r, g, b) != (0, 0, 0)  # the hovered point's frame was drawn
    non_white, colours = _not_blank(Path(res["screenshot"]))
    assert non_white > 0.05 and colours > 20, (non_white, colours)
    assert "reward 1: on the button" in res["legend"] and "reward -1: off the table" in res["legend"]
    tv = res["traverse"]  # no decoder: the first slider from low to high moves the nearest frame
    assert tv["before"]["decoded"] is None and tv["before"]["nearest"] != tv["after"]["nearest"], tv


def test_viridis_stops_are_matplotlibs():
    """The page's numeric colour scale, linear between its 17 stops, is matplotlib's viridis (the figures') to within
    6 levels of 255."""
    import matplotlib

    from srl.report.viewer import VIRIDIS

    t = np.linspace(0, 1, 2001)
    stops = np.array([[int(h[i:i + 2], 16) for i in (1, 3, 5)] for h in VIRIDIS], dtype=np.float64)
    x = t * (len(VIRIDIS) - 1)
    q = np.minimum(x.astype(int), len(VIRIDIS) - 2)
    lin = stops[q] * (1 - (x - q))[:, None] + stops[q + 1] * (x - q)[:, None]
    assert np.abs(lin - matplotlib.colormaps["viridis"](t)[:, :3] * 255).max() < 6


# The renderer's analytic page: six well-separated points, the learned view 3-D (box lo (0,0,0), hi (2,1,1): mid
# (1, .5, .5), unit 1/2; point 5 is the box's centre), the ground truth 2-D; one reward colour per point.
R_STATES = np.array([[0, 0, 0], [2, 0, 0], [0, 1, 0], [0, 0, 1], [2, 1, 1], [1, 0.5, 0.5]], dtype=np.float32)
R_GT = np.array([[0, 0], [4, 0], [0, 2], [4, 2], [2, 1], [1, 1.5]], dtype=np.float32)
R_REWARD = np.array([0, 1, -1, 5, 1, 0], dtype=np.float32)
R_COLOUR = {0: (0x1f, 0x77, 0xb4), 1: (0xd6, 0x27, 0x28), -1: (0x8c, 0x8c, 0x8c), 5: (0x2c, 0xa0, 0x2c)}  # viewer.py's


def _screen_3d(p, cam):
    """The learned view's map (viewer.js's header comment): orthographic, one unit for all axes, turntable camera."""
    mid, unit = np.array([1, 0.5, 0.5]), 0.5
    az, el = cam["az"], cam["el"]
    r = np.array([-np.sin(az), np.cos(az), 0])
    u = np.array([-np.sin(el) * np.cos(az), -np.sin(el) * np.sin(az), np.cos(el)])
    w = (np.asarray(p, dtype=np.float64) - mid) * unit
    return np.stack([cam["centre"][0] + cam["scale"] * w @ r, cam["centre"][1] - cam["scale"] * w @ u], axis=-1)


def _next_frame(b):
    """Wait until the page drew its next animation frame (the renderer's redraws are coalesced into one)."""
    b.call("Runtime.evaluate", {"expression": "new Promise(function (r) { requestAnimationFrame(function () { "
                                              "requestAnimationFrame(function () { r(1); }); }); })",
                                "awaitPromise": True})


def _pixels(b, tmp_path, name):
    from PIL import Image

    return np.asarray(Image.open(b.screenshot(tmp_path / name)).convert("RGB")).astype(np.int16)


@needs_chromium
def test_renderer_projects_picks_and_draws_points_as_the_camera_says(tmp_path):
    """The canvas renderer with analytic answers: each point's screen position is the camera's orthographic map and
    moves as the rotation matrix says; picking at it gives that point back; the pixel there has its colour; the
    pointer (real DevTools mouse events) hovers, clicks, orbits by the dragged distance, pans a 2-D view by it and
    zooms about itself; a numeric colouring's colour is Viridis at the point's value."""
    frames = np.full((6, 16, 16, 3), 200, np.uint8)
    path = write_viewer(tmp_path / "viewer.html", R_STATES, R_GT, R_REWARD, np.array([0, 0, 0, 1, 1, 1]), frames,
                        k=2, gt_names=["gx", "gy"])
    view_rect = "(function (v) { var r = document.querySelector('#viewer-view-' + v + ' .view-marks')" \
                ".getBoundingClientRect(); return [r.left, r.top]; })"
    with Chromium() as b:
        res = b.open(path.resolve().as_uri(), VIEWER_READY)
        assert res["value"]["state"] == "ready" and res["errors"] == [], res
        b.evaluate("viewer.markerRadius(9)")
        cam = b.evaluate("viewer.camera(0)")
        got = np.array([b.evaluate(f"viewer.project(0, {i})") for i in range(6)])
        np.testing.assert_allclose(got, _screen_3d(R_STATES, cam), atol=1e-3)
        np.testing.assert_allclose(got[5], cam["centre"], atol=1e-3)  # the box's centre is the view's
        rot = b.evaluate("viewer.rotate(0, 0.7, -0.3)")
        assert rot["az"] == pytest.approx(cam["az"] + 0.7) and rot["el"] == pytest.approx(cam["el"] - 0.3)
        assert rot["scale"] == pytest.approx(cam["scale"])  # the fit does not depend on the rotation
        after = np.array([b.evaluate(f"viewer.project(0, {i})") for i in range(6)])
        np.testing.assert_allclose(after, _screen_3d(R_STATES, rot), atol=1e-3)
        assert np.abs(after[:5] - got[:5]).max() > 30 and np.allclose(after[5], got[5], atol=1e-3)
        for v, pts in ((0, after), (1, np.array([b.evaluate(f"viewer.project(1, {i})") for i in range(6)]))):
            for i, (x, y) in enumerate(pts):
                assert b.evaluate(f"viewer.pick({v}, {x + 4}, {y - 3})") == i  # on the marker: that point
            assert b.evaluate(f"viewer.pick({v}, 2, 2)") is None  # nothing near the corner
        gt_px = np.array([b.evaluate(f"viewer.project(1, {i})") for i in range(6)])
        (x0, y0), x1, y2 = gt_px[0], gt_px[1, 0], gt_px[2, 1]  # 2-D: each axis linear (gx 0-4, gy 0-2), y up
        assert x1 > x0 + 100 and y2 < y0 - 100
        want = np.stack([x0 + (x1 - x0) * R_GT[:, 0] / 4, y0 + (y2 - y0) * R_GT[:, 1] / 2], axis=1)
        np.testing.assert_allclose(gt_px, want, atol=1e-3)
        # the pixels at the points have their colours (the ground-truth view: no mark there yet)
        img = _pixels(b, tmp_path, "points.png")
        ox, oy = b.evaluate(view_rect + "(1)")
        for i, (x, y) in enumerate(gt_px):
            assert np.abs(img[round(oy + y), round(ox + x)] - R_COLOUR[int(R_REWARD[i])]).max() <= 3, i
        lx, ly = b.evaluate(view_rect + "(0)")  # the learned view: point 0 lies under the sliders' state (cyan)
        assert np.abs(img[round(ly + after[0, 1]), round(lx + after[0, 0])] - (0x00, 0xc8, 0xff)).max() <= 3
        for i in range(1, 5):
            assert np.abs(img[round(ly + after[i, 1]), round(lx + after[i, 0])] - R_COLOUR[int(R_REWARD[i])]).max() <= 3

        def mouse(kind, x, y, **kw):
            b.call("Input.dispatchMouseEvent", {"type": kind, "x": float(x), "y": float(y), **kw})

        # hover and click with real mouse events
        mouse("mouseMoved", ox + gt_px[3, 0] + 2, oy + gt_px[3, 1] + 2)
        _next_frame(b)
        assert b.evaluate("document.getElementById('viewer-hover-info').textContent").startswith("frame 3 ")
        mouse("mousePressed", ox + gt_px[4, 0], oy + gt_px[4, 1], button="left", clickCount=1)
        mouse("mouseReleased", ox + gt_px[4, 0], oy + gt_px[4, 1], button="left", clickCount=1)
        assert b.evaluate("document.getElementById('viewer-pick-info').textContent").startswith("frame 4 ")
        _next_frame(b)
        img = _pixels(b, tmp_path, "selected.png")
        nb = read_page(path.read_text())[1]["nn"][4 * 2:4 * 2 + 2]
        assert np.abs(img[round(oy + gt_px[4, 1]), round(ox + gt_px[4, 0])]).max() <= 3  # selected: black
        for j in nb:
            assert np.abs(img[round(oy + gt_px[j, 1]), round(ox + gt_px[j, 0])] - (0xff, 0xd4, 0x00)).max() <= 3
        # a drag orbits the 3-D view by 0.008 rad a pixel, and pans the 2-D view by the dragged pixels
        c0 = b.evaluate("viewer.camera(0)")
        x0, y0 = lx + 40, ly + 40
        mouse("mousePressed", x0, y0, button="left", clickCount=1)
        for step in range(1, 6):
            mouse("mouseMoved", x0 + 10 * step, y0 - 4 * step, button="left", buttons=1)
        mouse("mouseReleased", x0 + 50, y0 - 20, button="left", clickCount=1)
        c1 = b.evaluate("viewer.camera(0)")
        assert c1["az"] == pytest.approx(c0["az"] - 50 * 0.008) and c1["el"] == pytest.approx(c0["el"] - 20 * 0.008)
        assert b.evaluate("document.getElementById('viewer-pick-info').textContent").startswith("frame 4 ")  # no click
        mouse("mousePressed", ox + 30, oy + 30, button="left", clickCount=1)
        for step in range(1, 5):
            mouse("mouseMoved", ox + 30 + 6 * step, oy + 30 + 5 * step, button="left", buttons=1)
        mouse("mouseReleased", ox + 54, oy + 50, button="left", clickCount=1)
        panned = np.array([b.evaluate(f"viewer.project(1, {i})") for i in range(6)])
        np.testing.assert_allclose(panned - gt_px, np.tile([24, 20], (6, 1)), atol=1e-3)
        # the wheel zooms about the pointer: the point under it stays, the others move away from it
        at = np.floor([ox + panned[2, 0], oy + panned[2, 1]])  # on point 2 (events land on whole pixels)
        mouse("mouseWheel", *at, deltaX=0, deltaY=-200)
        _next_frame(b)
        zoomed = np.array([b.evaluate(f"viewer.project(1, {i})") for i in range(6)])
        assert b.evaluate("viewer.camera(1)")["zoom"] == pytest.approx(np.exp(0.3))
        at -= [ox, oy]
        np.testing.assert_allclose(zoomed, at + (panned - at) * np.exp(0.3), atol=1e-3)
        assert np.abs(zoomed[2] - panned[2]).max() < 0.5 and np.abs(zoomed - panned).max() > 20
        assert b.evaluate("viewer.reset(1)")["zoom"] == 1
        # a numeric colouring: each point Viridis at its value (here the ground truth's x: 0, 4, 0, 4, 2, 1 of 0-4)
        b.evaluate("viewer.colour('gt0')")
        gt_px = np.array([b.evaluate(f"viewer.project(1, {i})") for i in range(6)])  # the colour bar takes room
        b.evaluate("viewer.clear()")
        _next_frame(b)
        img = _pixels(b, tmp_path, "viridis.png")
        from srl.report.viewer import VIRIDIS

        stops = np.array([[int(h[i:i + 2], 16) for i in (1, 3, 5)] for h in VIRIDIS])
        for i, want in enumerate([stops[0], stops[16], stops[0], (255, 0, 255), stops[8], stops[4]]):
            assert np.abs(img[round(oy + gt_px[i, 1]), round(ox + gt_px[i, 0])] - want).max() <= 3, i  # 3: hovered
        c1 = b.evaluate("viewer.camera(1)")  # the colour bar: 60 % of the height, its middle Viridis' middle stop
        assert np.abs(img[round(oy + c1["height"] * 0.5), round(ox + c1["width"] - 63)] - stops[8]).max() <= 3
        assert "ground truth: gx" in b.evaluate("document.getElementById('viewer-colour').selectedOptions[0].text")
        assert b.errors() == []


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
    (sweep / "viewers.html").write_text("<html></html>")  # srl-viewer's sweep page
    collect(sweep, draw=False)
    viewers = (sweep / "results.md").read_text().split("## Viewers")[1].split("##")[0]
    assert "- priors5_freeze3, seed 0: [viewer.html](1_p5/viewer.html)" in viewers and "ground_truth" not in viewers
    assert "- every job on one page: [viewers.html](viewers.html)" in viewers
    collect(sweep, draw=False, out_dir=tmp_path / "elsewhere")  # collected elsewhere: the link still resolves
    assert "(../sweep/1_p5/viewer.html)" in (tmp_path / "elsewhere" / "results.md").read_text()


FIXTURES = Path(__file__).resolve().parent / "fixtures" / "old_runs"


def test_decoder_export_decodes_as_the_decoder():
    """The int8 export (batch norms folded, the normalisation undone) decodes as the float decoder: a decoder with
    non-trivial batch-norm statistics, and a real run's reconstruction head on its slice of a split state."""
    import torch

    from srl.priors.decoder import ConvDecoder
    from srl.report.decoder_export import decode_exported, export_decoder, module_decoder
    from srl.report.evaluation import to_image
    from srl.run.run_folder import read_run

    torch.manual_seed(0)
    dec = ConvDecoder(state_dim=4, image_size=64)
    for m in dec.deconv:
        if isinstance(m, torch.nn.BatchNorm2d):
            m.running_mean.uniform_(-0.2, 0.2)
            m.running_var.uniform_(0.5, 2.0)
            m.weight.data.uniform_(0.5, 1.5)
            m.bias.data.uniform_(-0.1, 0.1)
    dec.eval()
    z = np.random.default_rng(0).normal(size=(8, 4)).astype(np.float32)
    for normalize in ("simple", "imagenet"):
        export = export_decoder(dec, normalize)
        with torch.no_grad():
            ref = np.clip(to_image(dec(torch.from_numpy(z)), normalize) * 255, 0, 255)
        got = decode_exported(export, z).astype(np.float64)
        assert got.shape == (8, 64, 64, 3) and ref.std() > 5  # a decoder whose frames differ
        assert np.abs(got - ref).mean() < 1.0 and np.abs(got - ref).max() < 8, np.abs(got - ref).max()
    q_bytes = sum(v.nbytes for key, v in export["arrays"].items() if key.endswith("_q"))
    assert q_bytes == sum(p.numel() for name, p in dec.named_parameters() if name.endswith("weight")
                          and p.ndim > 1)  # one byte a weight

    module = read_run(FIXTURES / "split_ae_inverse_reward").load_module().eval()
    head, start, stop = module.state_decoder()
    assert (start, stop) == (0, 1)  # split_ae_inverse_reward: the reconstruction decodes s1 alone
    export = module_decoder(module)
    states = np.load(FIXTURES / "split_ae_inverse_reward" / "states.npz")["states"][:8]
    with torch.no_grad():
        ref = np.clip(to_image(head(torch.from_numpy(states[:, :1])), module.hparams.normalize) * 255, 0, 255)
    assert np.abs(decode_exported(export, states) - ref).max() < 4
    assert module_decoder(read_run(FIXTURES / "priors5_inverse").load_module()) is None  # no reconstruction


def _train(run_dir: Path, data: Path, overrides: list[str]) -> Path:
    """A real srl-train run folder (a tiny one): trained, evaluated without its viewer, its config saved."""
    import yaml
    from hydra_utils import compose_train
    from omegaconf import OmegaConf

    from srl.run.training import run

    args = [f"dataset.dir={data}", "state_dim=3", "debug=fast", "callbacks.viewer=false", *overrides]
    run(compose_train(args, run_dir))
    (run_dir / ".hydra").mkdir(exist_ok=True)
    OmegaConf.save(compose_train(args, run_dir), run_dir / ".hydra" / "config.yaml")
    (run_dir / ".hydra" / "overrides.yaml").write_text(yaml.safe_dump(args[1:]))
    return run_dir


@pytest.fixture(scope="module")
def sweep(synthetic_dir, tmp_path_factory) -> Path:
    """A sweep folder of two real tiny runs: the priors (no decoder) and the autoencoder."""
    root = tmp_path_factory.mktemp("sweep") / "tiny_sweep"
    _train(root / "0_priors", synthetic_dir, [])
    _train(root / "1_autoencoder", synthetic_dir, ["method=autoencoder"])
    return root


@needs_chromium
def test_srl_viewer_writes_a_decoder_runs_traversal(sweep, tmp_path):
    """srl-viewer on the autoencoder's run folder: a page under 2 MB whose sliders decode in the page, as the
    exported decoder does in numpy and close to the run's decoder itself."""
    import torch

    from srl.report.decoder_export import decode_exported, module_decoder
    from srl.report.evaluation import to_image
    from srl.run.cli import viewer_main
    from srl.run.run_folder import read_run

    run = sweep / "1_autoencoder"
    page = tmp_path / "viewer.html"
    assert viewer_main([str(run), "--out", str(page)]) == 0
    assert page.stat().st_size < 2_000_000
    d, _ = read_page(page.read_text())
    assert d["traverse"]["decoder"]["columns"] == [0, 3]
    module = read_run(run).load_module()
    z = np.load(run / "states.npz")["states"][[0, 7]]
    with Chromium() as b:
        res = b.open(page.resolve().as_uri() + "#selftest&point=3", VIEWER_READY)
        assert res["value"]["state"] == "ready" and res["errors"] == [] and res["remote_requests"] == [], res
        tv = res["value"]["traverse"]
        assert tv["before"]["decoded"] != tv["after"]["decoded"], tv  # the slider changed the decoded frame
        js = np.array([b.evaluate(f"viewer.decode({json.dumps(s.tolist())})") for s in z], dtype=np.int16)
    ref = decode_exported(module_decoder(module), z).reshape(2, -1).astype(np.int16)
    assert np.abs(js - ref).max() <= 1  # the page's forward pass is the export's (rounding aside)
    with torch.no_grad():
        module.eval()
        full = np.clip(to_image(module.dae.decoder(torch.from_numpy(z)), module.hparams.normalize) * 255, 0, 255)
    assert np.abs(js - full.reshape(2, -1)).mean() < 1.5  # and the run's float decoder's, to int8 rounding


def test_srl_viewer_on_a_sweep_links_every_job(sweep, capsys):
    from srl.run.cli import viewer_main

    assert not (sweep / "0_priors" / "viewer.html").exists()  # the runs ran with callbacks.viewer=false
    assert viewer_main([str(sweep)]) == 0
    index = (sweep / "viewers.html").read_text()
    for job in ("0_priors", "1_autoencoder"):
        assert f'href="{job}/viewer.html"' in index and (sweep / job / "viewer.html").exists()
    assert "this priors run has no decoder" in index and "decoder: the checkpoint" in index
    stamp = (sweep / "0_priors" / "viewer.html").stat().st_mtime_ns
    assert viewer_main([str(sweep)]) == 0  # kept without --force
    assert (sweep / "0_priors" / "viewer.html").stat().st_mtime_ns == stamp
    assert "viewer.html kept" in capsys.readouterr().out


def test_srl_viewer_errors_are_one_line(tmp_path, capsys):
    import shutil

    from srl.run.cli import viewer_main

    run = tmp_path / "run"
    shutil.copytree(FIXTURES / "priors5_inverse", run)
    (run / "states.npz").unlink()
    with pytest.raises(SystemExit) as e:
        viewer_main([str(run)])
    err = capsys.readouterr().err.strip()
    assert e.value.code == 2 and len(err.splitlines()) == 1 and "states.npz: missing" in err
    with pytest.raises(SystemExit):
        viewer_main([str(tmp_path / "nowhere")])
    assert "no such run folder" in capsys.readouterr().err
