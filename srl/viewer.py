"""``viewer.html``: an interactive, self-contained view of a learned state space (issue 21).

One pure function of arrays, :func:`viewer_html` (learned states, ground truth, rewards, episodes, frames ->
an HTML string), and :func:`write_viewer` (the same, written to a file). No Lightning, Hydra or torch here;
:mod:`srl.evaluation` calls it at the end of every run and in ``srl-evaluate``.

The page (one file, no server, no network: plotly.js is inlined, the frames are embedded as JPEG sprite sheets
in ``data:`` URIs):

- left, the learned states in 3-D (2-D for ``state_dim`` 2; for ``state_dim`` > 3 the first three principal
  components of the states, with their share of the variance, or the first three dimensions with
  ``projection="first"``; for ``state_dim`` 1 the state against the step); right, the ground truth, the same
  frames in the same order (a linked view: the point under the pointer is marked in both);
- a colour selector: reward, sequence, step, split (training / validation) or any ground-truth axis;
- the frame of the point under the pointer, with its sequence, step and reward;
- a click on a point selects it: it and its ``k`` nearest neighbours *in the learned space* (exact, over the
  plotted points, self excluded, as :func:`srl.metrics.knn_indices`: the neighbours KNN-MSE averages over) are
  highlighted and joined to it in both views, and their frames and squared ground-truth distances are listed
  with their mean, that frame's KNN-MSE term.

Size rules (stated on the page too): at most ``max_points`` points are plotted (beyond that every s-th frame of
each sequence, s = ceil(N / max_points)); at most ``max_thumbs`` frames are embedded, as ``thumb_size`` px JPEG
(beyond that every t-th plotted frame of each sequence; a point without its own frame shows the nearest
embedded frame of its sequence, and the panel says which step that is). plotly.js itself is ~4.8 MB.

Why plotly rather than hand-written WebGL: its ``scatter3d`` already does what the page needs (WebGL
rendering of ~20k points, rotation/zoom, GPU picking for hover and click, colour bars) and writes a standalone
file with the library inlined; the custom part is a small script (``post_script``) that links the two views,
shows the frames and highlights the neighbours.
"""

from __future__ import annotations

import base64
import html
import io
import json
import math
from pathlib import Path

import numpy as np

from srl.metrics import knn_indices

__all__ = ["viewer_html", "write_viewer", "subsample", "project"]

REWARD_COLORS = {-1.0: "#8c8c8c", 0.0: "#1f77b4", 1.0: "#d62728", 10.0: "#d62728"}  # as srl.plots
OTHER_REWARD = "#2ca02c"
SEQUENCE_COLORS = ["#1f77b4", "#aec7e8", "#ff7f0e", "#ffbb78", "#2ca02c", "#98df8a", "#d62728", "#ff9896",
                   "#9467bd", "#c5b0d5", "#8c564b", "#c49c94", "#e377c2", "#f7b6d2", "#7f7f7f", "#c7c7c7",
                   "#bcbd22", "#dbdb8d", "#17becf", "#9edae5"]  # matplotlib's tab20, as srl.plots
ATLAS_COLS = 64  # thumbnails per sprite-sheet row; a sheet holds ATLAS_COLS² of them


def positions_in_sequence(episode: np.ndarray) -> np.ndarray:
    """The position of every frame within its sequence (0, 1, ... in the order the frames are stored)."""
    episode = np.asarray(episode)
    pos = np.empty(len(episode), dtype=np.int64)
    for e in np.unique(episode):
        idx = np.flatnonzero(episode == e)
        pos[idx] = np.arange(len(idx))
    return pos


def subsample(episode: np.ndarray, max_count: int) -> tuple[np.ndarray, int]:
    """(indices, stride): every ``stride``-th frame of each sequence (its first frame included), with ``stride``
    = ceil(N / max_count), so that at most about ``max_count`` frames are kept; stride 1 keeps all."""
    n = len(episode)
    stride = max(1, math.ceil(n / max(1, int(max_count))))
    return np.flatnonzero(positions_in_sequence(episode) % stride == 0), stride


def project(x: np.ndarray, mode: str = "pca") -> tuple[np.ndarray, str, list[str]]:
    """(coordinates (n, <= 3), what they are, axis names) of states ``x`` (n, d): the states themselves for
    d <= 3; for d > 3 the first three principal components (``mode="pca"``) or dimensions (``"first"``)."""
    x = np.asarray(x, dtype=np.float64)
    d = x.shape[1]
    if d <= 3:
        return x, f"the {d}-D states themselves", [f"s{i + 1}" for i in range(d)]
    if mode == "first":
        return x[:, :3], f"the first 3 of {d} dimensions", ["s1", "s2", "s3"]
    if mode != "pca":
        raise ValueError(f"projection: expected pca or first, got {mode!r}")
    c = x - x.mean(axis=0)
    _, sv, vt = np.linalg.svd(c, full_matrices=False)
    var = sv ** 2
    share = var[:3] / var.sum() if var.sum() > 0 else np.zeros(3)
    pct = ", ".join(f"{100 * s:.0f} %" for s in share)
    return c @ vt[:3].T, f"PCA of the {d}-D states: first 3 components ({pct} of the variance)", ["PC1", "PC2", "PC3"]


def _b64(a: np.ndarray, dtype) -> str:
    return base64.b64encode(np.ascontiguousarray(a, dtype=dtype).tobytes()).decode("ascii")


def _thumbnails(frames: np.ndarray, size: int, quality: int) -> list[str]:
    """JPEG sprite sheets (``data:`` URIs) of ``frames`` (n, H, W, 3) uint8, each resized to ``size`` px, in rows of
    ``ATLAS_COLS``; one sheet per ATLAS_COLS² frames. One JPEG per sheet, not per frame: a per-frame JPEG header
    (~600 bytes) would be as large as a small frame's data."""
    from PIL import Image

    per = ATLAS_COLS * ATLAS_COLS
    out = []
    for start in range(0, len(frames), per):
        chunk = frames[start:start + per]
        rows = math.ceil(len(chunk) / ATLAS_COLS)
        sheet = Image.new("RGB", (min(len(chunk), ATLAS_COLS) * size, rows * size), (255, 255, 255))
        for j, f in enumerate(chunk):
            img = Image.fromarray(np.ascontiguousarray(f, dtype=np.uint8))
            if img.size != (size, size):
                img = img.resize((size, size), Image.Resampling.BOX)
            sheet.paste(img, ((j % ATLAS_COLS) * size, (j // ATLAS_COLS) * size))
        buf = io.BytesIO()
        sheet.save(buf, format="JPEG", quality=quality, optimize=True)
        out.append("data:image/jpeg;base64," + base64.b64encode(buf.getvalue()).decode("ascii"))
    return out


def _view_coords(x: np.ndarray, step: np.ndarray, mode: str) -> tuple[np.ndarray, str, list[str]]:
    coords, what, axes = project(x, mode)
    if coords.shape[1] == 1:  # a 1-D state: plotted against the step, which is not part of it
        coords = np.stack([coords[:, 0], step.astype(np.float64)], axis=1)
        what, axes = what + " (against the step)", [axes[0], "step"]
    return coords, what, axes


def _figure(learned: np.ndarray, gt: np.ndarray, axes_l: list[str], axes_g: list[str], titles: list[str],
            colors: list[str]):
    import plotly.graph_objects as go
    from plotly.subplots import make_subplots

    dims = [learned.shape[1], gt.shape[1]]
    specs = [[{"type": "scene" if d == 3 else "xy"} for d in dims]]
    fig = make_subplots(rows=1, cols=2, specs=specs, subplot_titles=titles, horizontal_spacing=0.06)
    for col, (c, axes) in enumerate(((learned, axes_l), (gt, axes_g)), start=1):
        three = c.shape[1] == 3
        scatter = go.Scatter3d if three else go.Scattergl
        xyz = {"x": c[:, 0].astype(np.float32), "y": c[:, 1].astype(np.float32)}
        if three:
            xyz["z"] = c[:, 2].astype(np.float32)
        fig.add_trace(scatter(mode="markers", hoverinfo="none", showlegend=False, **xyz,
                              marker={"size": 2.5 if three else 4, "color": colors}), row=1, col=col)
        if three:
            fig.update_scenes(dict(xaxis_title=axes[0], yaxis_title=axes[1], zaxis_title=axes[2], aspectmode="data",
                                   camera={"eye": {"x": 1.6, "y": 1.6, "z": 1.0}}), row=1, col=col)
        else:
            fig.update_xaxes(title_text=axes[0], row=1, col=col)
            fig.update_yaxes(title_text=axes[1], row=1, col=col, scaleanchor=None)
    # auxiliary traces, per view: 2/3 lines query -> neighbours, 4/5 query + neighbours, 6/7 point under the pointer
    for kind in ("lines", "picked", "hover"):
        for col, c in enumerate((learned, gt), start=1):
            three = c.shape[1] == 3
            scatter = go.Scatter3d if three else go.Scatter
            empty = {"x": [], "y": [], **({"z": []} if three else {})}
            if kind == "lines":
                kw = {"mode": "lines", "line": {"color": "#000000", "width": 3 if three else 1.5}}
            elif kind == "picked":
                kw = {"mode": "markers", "marker": {"size": 7 if three else 10, "color": "#ffd400",
                                                    "line": {"color": "#000000", "width": 1}}}
            else:
                kw = {"mode": "markers", "marker": {"size": 8 if three else 12, "color": "#ff00ff", "opacity": 0.8}}
            fig.add_trace(scatter(hoverinfo="skip", showlegend=False, **empty, **kw), row=1, col=col)
    fig.update_layout(template="plotly_white", margin={"l": 10, "r": 10, "t": 40, "b": 10}, uirevision="keep",
                      hovermode="closest", dragmode="orbit" if 3 in dims else "zoom")
    return fig


def viewer_html(states, ground_truth, reward, episode, frames, *, step=None, val_mask=None, k: int = 5,
                title: str = "", gt_names=None, projection: str = "pca", max_points: int = 20000,
                max_thumbs: int = 6000, thumb_size: int = 64, jpeg_quality: int = 80, info: dict | None = None) -> str:
    """The page (module docstring) as one HTML string.

    ``states`` (N, d) learned states, ``ground_truth`` (N, D), ``reward`` (N,), ``episode`` (N,), ``frames``
    (N, H, W, 3) uint8 (a memory map is fine: only the embedded frames are read); ``step`` (N,) the step within
    the sequence (default: the position in it); ``val_mask`` (N,) bool, the validation frames; ``k``: the
    neighbours highlighted (as the KNN-MSE's k); ``gt_names``: the ground-truth axes' names. ``info``, when
    given, is filled with what was embedded (counts, strides, projection)."""
    states = np.asarray(states, dtype=np.float64)
    gt = np.asarray(ground_truth, dtype=np.float64)
    if gt.ndim == 1:
        gt = gt[:, None]
    states = states[:, None] if states.ndim == 1 else states
    reward = np.asarray(reward, dtype=np.float64).reshape(-1)
    episode = np.asarray(episode).reshape(-1)
    n = len(states)
    if not (len(gt) == len(reward) == len(episode) == len(frames) == n):
        raise ValueError(f"states, ground truth, reward, episode and frames must have one row per frame: {len(states)}, "
                         f"{len(gt)}, {len(reward)}, {len(episode)}, {len(frames)}")
    if n < 2:
        raise ValueError(f"need at least 2 frames, got {n}")
    step = positions_in_sequence(episode) if step is None else np.asarray(step).reshape(-1)
    gt_names = list(gt_names) if gt_names is not None else [f"gt{i + 1}" for i in range(gt.shape[1])]

    keep, stride = subsample(episode, max_points)
    s, g, r, ep, st = states[keep], gt[keep], reward[keep], episode[keep], step[keep]
    m = len(keep)
    kk = max(1, min(int(k), m - 1))
    nn = knn_indices(s, k=kk)
    sq = ((g[nn] - g[:, None, :]) ** 2).sum(axis=-1)  # squared ground-truth distance to each neighbour
    thumb_rows, tstride = subsample(ep, max_thumbs)  # rows of the plotted points that carry their own frame
    thumb_of = np.empty(m, dtype=np.int64)  # per plotted point, the embedded frame shown for it: its own or
    pos = positions_in_sequence(ep)           # the nearest embedded one of its sequence (the earlier on a tie)
    has = np.zeros(m, dtype=bool)
    has[thumb_rows] = True
    rank = np.cumsum(has) - 1  # rank[row]: the embedded frame of a row that has one
    for e in np.unique(ep):
        rows = np.flatnonzero(ep == e)
        own = rows[has[rows]]
        j = np.clip(np.searchsorted(pos[own], pos[rows]), 1, max(1, len(own) - 1)) if len(own) > 1 else np.zeros(
            len(rows), dtype=np.int64)
        if len(own) > 1:
            j = np.where(np.abs(pos[own][j] - pos[rows]) < np.abs(pos[own][j - 1] - pos[rows]), j, j - 1)
        thumb_of[rows] = rank[own[j]]
    thumb_frames = np.asarray(frames[keep[thumb_rows]])
    sheets = _thumbnails(thumb_frames, thumb_size, jpeg_quality)

    learned, what_l, axes_l = _view_coords(s, st, projection)
    gview, what_g, axes_g = _view_coords(g, st, "first")
    axes_g = [gt_names[i] if a.startswith("s") and a[1:].isdigit() else a
              for i, a in enumerate(axes_g)] if gt.shape[1] <= 3 else axes_g
    titles = [f"learned states ({what_l.replace('the ', '', 1)})", "ground truth"]
    colors = [REWARD_COLORS.get(float(v), OTHER_REWARD) for v in r]  # the page's first colouring: by reward
    fig = _figure(learned, gview, axes_l, axes_g, titles, colors)

    rules = []
    if stride > 1:
        rules.append(f"{m} of {n} frames plotted: every {stride}th frame of each sequence (at most ~{max_points})")
    else:
        rules.append(f"all {n} frames plotted")
    if tstride > 1:
        rules.append(f"{len(thumb_rows)} frames embedded ({thumb_size} px JPEG): every {tstride}th plotted frame of "
                     "each sequence; other points show the nearest embedded frame of their sequence")
    else:
        rules.append(f"every plotted frame embedded ({thumb_size} px JPEG)")
    data = {
        "n": int(m), "n_total": int(n), "k": int(kk), "d": int(states.shape[1]), "D": int(gt.shape[1]),
        "three": [learned.shape[1] == 3, gview.shape[1] == 3],
        "learned": _b64(learned, np.float32), "gview": _b64(gview, np.float32),
        "gt": _b64(g, np.float32), "gt_names": gt_names,
        "episode": _b64(ep, np.int32), "step": _b64(st, np.int32), "reward": _b64(r, np.float32),
        "index": _b64(keep, np.int32), "val": None if val_mask is None else _b64(np.asarray(val_mask)[keep], np.uint8),
        "nn": _b64(nn, np.int32), "sq": _b64(sq, np.float32), "knn_mse": float(sq.mean()),
        "thumb_of": _b64(thumb_of, np.int32), "thumb_index": _b64(keep[thumb_rows], np.int32),
        "thumb_step": _b64(st[thumb_rows], np.int32), "thumb_size": int(thumb_size), "atlas_cols": ATLAS_COLS,
        "n_sheets": len(sheets),
        "reward_colors": {f"{key:g}": c for key, c in REWARD_COLORS.items()}, "other_reward": OTHER_REWARD,
        "sequence_colors": SEQUENCE_COLORS,
    }
    if info is not None:
        info.update({"frames": n, "plotted": m, "point_stride": stride, "embedded_frames": len(thumb_rows),
                     "thumb_stride": tstride, "k": kk, "projection": what_l, "sheets": len(sheets)})
    from plotly.offline import get_plotlyjs

    fig_html = fig.to_html(full_html=False, include_plotlyjs=False, post_script=_SCRIPT, div_id="viewer-plot",
                           default_height="100%", default_width="100%",
                           config={"displaylogo": False, "responsive": True})
    head_title = html.escape(f"{title} - state-space viewer" if title else "state-space viewer")
    sheets_html = "".join(f'<img id="viewer-sheet-{i}" class="sheet" alt="" src="{u}">' for i, u in enumerate(sheets))
    return _PAGE.format(
        title=head_title, heading=html.escape(title or "state-space viewer"),
        summary=html.escape(f"learned: {what_l}; ground truth: {', '.join(gt_names)}; "
                            f"click a point: its k = {kk} nearest neighbours in learned space (KNN-MSE's k); "
                            + "; ".join(rules) + "."),
        data=json.dumps(data).replace("</", "<\\/"), figure=fig_html, sheets=sheets_html,
        plotlyjs=get_plotlyjs().replace("</script", "<\\/script"))


def write_viewer(path, *args, **kwargs) -> Path:
    """:func:`viewer_html` written to ``path`` (its folder created); returns the path."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(viewer_html(*args, **kwargs), encoding="utf-8")
    return path


_PAGE = """<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>{title}</title>
<script>
window.viewerErrors = [];
window.viewerMarks = {{}};
function viewerMark(name) {{ window.viewerMarks[name] = Math.round(performance.now()); }}
function viewerFail(msg) {{
  window.viewerErrors.push(String(msg));
  var s = document.getElementById("viewer-status");  // the head's errors are written once the status exists
  if (!s) {{ document.addEventListener("DOMContentLoaded", function () {{ viewerFail.show(); }}); return; }}
  viewerFail.show();
}}
viewerFail.show = function () {{
  var s = document.getElementById("viewer-status");
  if (s && window.viewerErrors.length) {{ s.setAttribute("data-state", "error"); s.textContent = "viewer-error: " + window.viewerErrors.join(" | "); }}
}}
window.addEventListener("error", function (e) {{ viewerFail((e.message || "error") + " at " + (e.filename || "") +
  ":" + (e.lineno || "")); }});
window.addEventListener("unhandledrejection", function (e) {{ viewerFail("unhandled rejection: " + (e.reason &&
  (e.reason.stack || e.reason.message) || e.reason)); }});
</script>
<style>
body {{ font-family: sans-serif; margin: 0; padding: 8px 12px; color: #222; }}
h1 {{ font-size: 17px; margin: 2px 0 4px 0; }}
#viewer-summary {{ font-size: 12px; color: #555; margin-bottom: 6px; }}
#viewer-main {{ display: flex; gap: 10px; height: calc(100vh - 92px); min-height: 420px; }}
#viewer-plotbox {{ flex: 1 1 auto; min-width: 0; }}
#viewer-panel {{ order: 2; flex: 0 0 300px; font-size: 12px; overflow-y: auto; }}
#viewer-frame {{ width: 192px; height: 192px; border: 1px solid #999; image-rendering: pixelated; background: #eee; }}
.nb canvas {{ width: 64px; height: 64px; border: 1px solid #bbb; image-rendering: pixelated; }}
.nb {{ display: inline-block; margin: 2px; text-align: center; font-size: 10px; }}
#viewer-legend span {{ display: inline-block; margin-right: 8px; }}
#viewer-legend i {{ display: inline-block; width: 10px; height: 10px; margin-right: 3px; vertical-align: middle; }}
.sheet {{ display: none; }}
#viewer-status {{ color: #888; }}
#viewer-status[data-state=error] {{ color: #d00; font-weight: bold; }}
</style></head>
<body>
<h1>{heading}</h1>
<div id="viewer-summary">{summary} <span id="viewer-status" data-state="loading">loading</span></div>
{sheets}
<script type="application/json" id="viewer-data">{data}</script>
<script>viewerMark("parsed-head");</script>
<script>{plotlyjs}</script>
<script>viewerMark("plotly.js");</script>
<div id="viewer-main">
<div id="viewer-panel">
<label>colour by <select id="viewer-colour"></select></label>
<div id="viewer-legend"></div>
<p><b>point under the pointer</b> <span id="viewer-hover-info">(hover a point)</span></p>
<canvas id="viewer-frame" width="192" height="192"></canvas>
<p><b>selected</b> <span id="viewer-pick-info">(click a point)</span> <button id="viewer-clear">clear</button></p>
<div id="viewer-neighbours"></div>
</div>
<div id="viewer-plotbox">{figure}</div>
</div>
</body></html>
"""

# The linking script: plotly's post_script, run once Plotly.newPlot has drawn the figure ({plot_id}: its div).
_SCRIPT = r"""
(function (init) {
  if (document.readyState === "loading") document.addEventListener("DOMContentLoaded", init); else init();
})(function () {
viewerMark("figure");
var gd = document.getElementById("{plot_id}");
var D = JSON.parse(document.getElementById("viewer-data").textContent);
function dec(b64, T) { var s = atob(b64), u = new Uint8Array(s.length); for (var i = 0; i < s.length; i++) u[i] = s.charCodeAt(i);
  return new T(u.buffer); }
var n = D.n, k = D.k, L = dec(D.learned, Float32Array), G = dec(D.gview, Float32Array), GT = dec(D.gt, Float32Array);
var EP = dec(D.episode, Int32Array), ST = dec(D.step, Int32Array), RW = dec(D.reward, Float32Array);
var IDX = dec(D.index, Int32Array), NN = dec(D.nn, Int32Array), SQ = dec(D.sq, Float32Array);
var VAL = D.val ? dec(D.val, Uint8Array) : null, TH = dec(D.thumb_of, Int32Array), TST = dec(D.thumb_step, Int32Array);
var dims = [D.three[0] ? 3 : 2, D.three[1] ? 3 : 2], views = [L, G];
var sheets = []; for (var i = 0; i < D.n_sheets; i++) sheets.push(document.getElementById("viewer-sheet-" + i));
var frame = document.getElementById("viewer-frame"), fctx = frame.getContext("2d", {willReadFrequently: true});
function drawThumb(ctx, t, w, h) {
  var per = D.atlas_cols * D.atlas_cols, sh = sheets[Math.floor(t / per)], j = t % per, s = D.thumb_size;
  ctx.imageSmoothingEnabled = false;
  ctx.drawImage(sh, (j % D.atlas_cols) * s, Math.floor(j / D.atlas_cols) * s, s, s, 0, 0, w, h);
}
function label(i) { return "frame " + IDX[i] + " (sequence " + EP[i] + ", step " + ST[i] + ", reward " + RW[i] +
  (VAL ? (VAL[i] ? ", validation" : ", training") : "") + ")"; }
function coords(v, list) {  // {x, y[, z]} of the points in list (-1: a gap between line segments)
  var d = dims[v], a = views[v], o = {x: [], y: []}; if (d === 3) o.z = [];
  list.forEach(function (i) { ["x", "y", "z"].slice(0, d).forEach(function (c, j) { o[c].push(i < 0 ? null : a[i * d + j]); }); });
  return o;
}
function restyle(traces, lists) {  // one Plotly.restyle call for several auxiliary traces (trace t: view t % 2)
  var u = {x: [], y: [], z: [], "marker.color": []};
  traces.forEach(function (t, j) { var o = coords(t % 2, lists[j]); u.x.push(o.x); u.y.push(o.y); u.z.push(o.z || []);
    u["marker.color"].push(t === 4 || t === 5 ? lists[j].map(function (_, r) { return r ? "#ffd400" : "#000000"; })
      : (t >= 6 ? "#ff00ff" : "#000000")); });
  return Plotly.restyle(gd, u, traces);
}
// colouring
var sel = document.getElementById("viewer-colour"), legend = document.getElementById("viewer-legend");
var opts = [["reward", "reward"], ["sequence", "sequence"], ["step", "step"]];
if (VAL) opts.push(["split", "split (training / validation)"]);
D.gt_names.forEach(function (nm, j) { opts.push(["gt" + j, "ground truth: " + nm]); });
opts.forEach(function (o) { var e = document.createElement("option"); e.value = o[0]; e.textContent = o[1]; sel.appendChild(e); });
function swatches(items) { legend.innerHTML = items.map(function (it) { return '<span><i style="background:' + it[0] +
  '"></i>' + it[1] + "</span>"; }).join(""); }
function colour(what, legendOnly) {  // legendOnly: the figure already has these colours (the first, reward)
  var c = new Array(n), numeric = null, i;
  if (what === "reward") { for (i = 0; i < n; i++) c[i] = D.reward_colors[String(RW[i])] || D.other_reward;
    var seen = {}; for (i = 0; i < n; i++) seen[RW[i]] = 1;
    swatches(Object.keys(seen).map(Number).sort(function (a, b) { return a - b; }).map(function (r) {
      return [D.reward_colors[String(r)] || D.other_reward, "reward " + r]; })); }
  else if (what === "sequence") { for (i = 0; i < n; i++) c[i] = D.sequence_colors[((EP[i] % 20) + 20) % 20];
    legend.textContent = "20 colours, cycled over the sequences"; }
  else if (what === "split") { for (i = 0; i < n; i++) c[i] = VAL[i] ? "#d62728" : "#1f77b4";
    swatches([["#1f77b4", "training"], ["#d62728", "validation"]]); }
  else { numeric = new Array(n);
    if (what === "step") for (i = 0; i < n; i++) numeric[i] = ST[i];
    else { var j = Number(what.slice(2)); for (i = 0; i < n; i++) numeric[i] = GT[i * D.D + j]; }
    legend.textContent = ""; }
  var upd = numeric ? {"marker.color": [numeric, numeric], "marker.colorscale": "Viridis", "marker.showscale": [false, true],
      "marker.colorbar.title.text": sel.options[sel.selectedIndex].text, "marker.colorbar.len": 0.6}
    : {"marker.color": [c, c], "marker.showscale": [false, false]};
  return legendOnly ? null : Plotly.restyle(gd, upd, [0, 1]);
}
sel.addEventListener("change", function () { colour(sel.value); });
// the point under the pointer
var hoverInfo = document.getElementById("viewer-hover-info"), pendingHover = null, hoverScheduled = false;
function showFrame(i) {
  var t = TH[i], own = TST[t] === ST[i];
  drawThumb(fctx, t, frame.width, frame.height);
  hoverInfo.textContent = label(i) + (own ? "" : "; frame shown: step " + TST[t] + ", the nearest embedded one");
}
function hover(i) {
  showFrame(i); pendingHover = i;
  if (hoverScheduled) return; hoverScheduled = true;
  requestAnimationFrame(function () { hoverScheduled = false; var j = pendingHover;
    restyle([6, 7], [[j], [j]]); });
}
// selection: the point and its k nearest neighbours in learned space
var pickInfo = document.getElementById("viewer-pick-info"), nbBox = document.getElementById("viewer-neighbours");
function select(i) {
  var nb = Array.prototype.slice.call(NN, i * k, i * k + k), lines = [], mean = 0;
  nb.forEach(function (j) { lines.push(i, j, -1); });
  restyle([2, 3, 4, 5], [lines, lines, [i].concat(nb), [i].concat(nb)]);
  nbBox.innerHTML = "";
  [i].concat(nb).forEach(function (j, r) {
    var box = document.createElement("div"), cv = document.createElement("canvas"), cap = document.createElement("div");
    box.className = "nb"; cv.width = D.thumb_size; cv.height = D.thumb_size; drawThumb(cv.getContext("2d"), TH[j], cv.width, cv.height);
    if (r > 0) mean += SQ[i * k + r - 1];
    cap.textContent = r === 0 ? "selected" : "nn " + r + ": " + SQ[i * k + r - 1].toPrecision(3);
    box.title = label(j); box.appendChild(cv); box.appendChild(cap); nbBox.appendChild(box);
  });
  mean /= k;
  pickInfo.textContent = label(i) + ". Its " + k + " nearest neighbours in learned space (yellow, joined to it in both " +
    "views; it is black), with their squared ground-truth distance; mean " + mean.toPrecision(3) + " (this frame's KNN-MSE term; " +
    "KNN-MSE over the plotted points " + D.knn_mse.toPrecision(3) + ")";
  showFrame(i);
}
function clearSel() { restyle([2, 3, 4, 5], [[], [], [], []]);
  nbBox.innerHTML = ""; pickInfo.textContent = "(click a point)"; }
document.getElementById("viewer-clear").addEventListener("click", clearSel);
function pointOf(e) { var p = e && e.points && e.points[0]; return p && p.curveNumber < 2 ? p.pointNumber : null; }
gd.on("plotly_hover", function (e) { var i = pointOf(e); if (i !== null) hover(i); });
gd.on("plotly_click", function (e) { var i = pointOf(e); if (i !== null) select(i); });
window.viewer = {hover: hover, select: select, clear: clearSel, colour: colour, data: D};
function ready() {
  var status = document.getElementById("viewer-status");
  if (status.getAttribute("data-state") === "error") return;
  var t0 = performance.now();
  colour("reward", true);
  if (location.hash.indexOf("selftest") >= 0) {  // the browser test: hover and select the first point
    hover(0); select(0);
    var px = fctx.getImageData(frame.width / 2, frame.height / 2, 1, 1).data;
    status.setAttribute("data-frame-pixel", px[0] + "," + px[1] + "," + px[2] + "," + px[3]);
    status.setAttribute("data-selftest-ms", (performance.now() - t0).toFixed(1));
  }
  viewerMark("ready");
  status.setAttribute("data-marks", JSON.stringify(window.viewerMarks));
  status.setAttribute("data-load-ms", performance.now().toFixed(0));
  status.setAttribute("data-state", "ready");
  status.textContent = "viewer-ready (" + n + " points, " + performance.now().toFixed(0) + " ms after navigation)";
}
function whenSheets() { return Promise.all(sheets.map(function (s) { return s.decode ? s.decode().catch(function () {}) : null; })); }
whenSheets().then(ready).catch(function (e) { viewerFail(e && (e.stack || e.message) || e); });
});
"""
