"""``viewer.html``: an interactive, self-contained view of a learned state space (issues 21, 40).

One pure function of arrays, :func:`viewer_html` (learned states, ground truth, rewards, episodes, frames ->
an HTML string), and :func:`write_viewer` (the same, written to a file). No Lightning, Hydra or torch here;
:mod:`srl.report.evaluation` calls it at the end of every run and in ``srl-evaluate``, :mod:`srl.run.run_viewer`
(``srl-viewer``) on demand.

The page (one file, no server, no network, nothing beside it, no library: the arrays are inlined gzipped in base64
and unzipped by the page, the frames are embedded as JPEG sprite sheets in ``data:`` URIs, the points are drawn by
the page's own script on plain ``<canvas>`` 2D):

- left, the learned states in 3-D (2-D for ``state_dim`` 2; for ``state_dim`` > 3 the first three principal
  components of the states, with their share of the variance, or the first three dimensions with
  ``projection="first"``; for ``state_dim`` 1 the state against the step); right, the ground truth, the same
  frames in the same order (a linked view: the point under the pointer is marked in both);
- a colour selector: reward, sequence, step, split (training / validation) or any ground-truth axis;
- the frame of the point under the pointer, with its sequence, step and reward;
- a click on a point selects it: it and its ``k`` nearest neighbours *in the learned space* (exact, over the
  plotted points, self excluded, as :func:`srl.metrics.scores.knn_indices`: the neighbours KNN-MSE averages over) are
  highlighted and joined to it in both views, and their frames and squared ground-truth distances are listed
  with their mean, that frame's KNN-MSE term;
- the latent traversal: a slider per state dimension (up to ``MAX_SLIDERS``) over its observed range, the frame the
  run's decoder makes of the sliders' state (the decoder exported in int8 by :mod:`srl.report.decoder_export`, run
  in plain JS) when the run has one, the nearest real frame to it, and the state drawn in the learned view.

Size rules (stated on the page too): at most ``max_points`` points are plotted (beyond that every s-th frame of
each sequence, s = ceil(N / max_points)); at most ``max_thumbs`` frames are embedded, as ``thumb_size`` px JPEG
(beyond that every t-th plotted frame of each sequence; a point without its own frame shows the nearest
embedded frame of its sequence, and the panel says which step that is). The weights of every part: docs/viewer.md.

Why our own canvas-2D renderer rather than plotly.js (the page's library until issue 40): plotly's ``scatter3d`` is
WebGL, and in a browser without a GPU (headless, a VM, a remote desktop) WebGL is software (SwiftShader): its
bundle alone with two 60-point 3-D scenes took 2.81 s to draw on a quiet machine, above the page's whole 3 s
budget. The page needs little of it: orthographic orbit views of points, a nearest-point search for hover and
click, a colour bar; ``viewer.js`` draws that (docs/viewer.md says what was lost).
"""

from __future__ import annotations

import base64
import gzip
import html
import io
import json
import math
import re
import string
from pathlib import Path

import numpy as np

from srl.files import write_text
from srl.metrics.scores import knn_indices

__all__ = ["viewer_html", "write_viewer", "subsample", "project", "read_page", "pack_arrays", "unpack_arrays"]

REWARD_COLORS = {-1.0: "#8c8c8c", 0.0: "#1f77b4", 1.0: "#d62728", 10.0: "#d62728"}  # as srl.report.plots
OTHER_REWARD = "#2ca02c"
SEQUENCE_COLORS = ["#1f77b4", "#aec7e8", "#ff7f0e", "#ffbb78", "#2ca02c", "#98df8a", "#d62728", "#ff9896",
                   "#9467bd", "#c5b0d5", "#8c564b", "#c49c94", "#e377c2", "#f7b6d2", "#7f7f7f", "#c7c7c7",
                   "#bcbd22", "#dbdb8d", "#17becf", "#9edae5"]  # matplotlib's tab20, as srl.report.plots
ATLAS_COLS = 32  # thumbnails per sprite-sheet row; a sheet holds ATLAS_COLS² of them (2048 px: decoded in parallel)
MAX_SLIDERS = 32  # the latent traversal's sliders: one per state dimension, up to this many
_JS_TYPES = {"<f4": "Float32Array", "<i4": "Int32Array", "<u2": "Uint16Array", "|u1": "Uint8Array",
             "|i1": "Int8Array"}  # the dtypes pack_arrays writes (viewer.js reads them as these typed arrays)
# the numeric colourings' scale: matplotlib's viridis (the figures') at 17 evenly spaced points, which the page
# interpolates linearly (within 6 levels of 255 of the full map: tests/test_viewer.py)
VIRIDIS = ["#440154", "#48186a", "#472d7b", "#424086", "#3b528b", "#33638d", "#2c728e", "#26828e", "#21918c",
           "#1fa088", "#28ae80", "#3fbc73", "#5ec962", "#84d44b", "#addc30", "#d8e219", "#fde725"]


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


def project(x: np.ndarray, mode: str = "components") -> tuple[np.ndarray, str, list[str]]:
    """(coordinates (n, <= 3), what they are, axis names) of states ``x`` (n, d): the states themselves for
    d <= 3; for d > 3 the first three principal components (``mode="components"``) or dimensions (``"first"``)."""
    x = np.asarray(x, dtype=np.float64)
    d = x.shape[1]
    if d <= 3:
        return x, f"the {d}-D states themselves", [f"s{i + 1}" for i in range(d)]
    if mode == "first":
        return x[:, :3], f"the first 3 of {d} dimensions", ["s1", "s2", "s3"]
    if mode != "components":
        raise ValueError(f"projection: expected components or first, got {mode!r}")
    c = x - x.mean(axis=0)
    _, sv, vt = np.linalg.svd(c, full_matrices=False)
    var = sv ** 2
    share = var[:3] / var.sum() if var.sum() > 0 else np.zeros(3)
    pct = ", ".join(f"{100 * s:.0f} %" for s in share)
    return c @ vt[:3].T, f"PCA of the {d}-D states: first 3 components ({pct} of the variance)", ["PC1", "PC2", "PC3"]


def ordinal(k: int) -> str:
    """2 -> "2nd", 11 -> "11th"."""
    suffix = "th" if 10 <= k % 100 <= 20 else {1: "st", 2: "nd", 3: "rd"}.get(k % 10, "th")
    return f"{k}{suffix}"


def _b64(a: np.ndarray, dtype) -> str:
    return base64.b64encode(np.ascontiguousarray(a, dtype=dtype).tobytes()).decode("ascii")


def _thumbnails(frames: np.ndarray, size: int, quality: int) -> list[str]:
    """JPEG sprite sheets (``data:`` URIs) of ``frames`` (n, H, W, 3) uint8, each resized to ``size`` px, in rows of
    ``ATLAS_COLS``; one sheet per ATLAS_COLS² frames. One JPEG per sheet, not per frame: a per-frame JPEG header
    (~600 bytes) would be as large as a small frame's data."""
    from PIL import Image  # lazy: PIL (a slow import), only when a viewer page is written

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


def _views(coords: list[np.ndarray], axes: list[list[str]], titles: list[str]) -> list[dict]:
    """What the page draws of each view (learned, ground truth): its dimensions (2 or 3: a 3-D view orbits, a 2-D
    view pans), its axis titles and its title. The coordinates themselves travel in the arrays, written once."""
    return [{"dims": int(c.shape[1]), "axes": list(a), "title": t}
            for c, a, t in zip(coords, axes, titles, strict=True)]


def _reward_labels(reward_meaning) -> dict[str, str]:
    """``dataset.json``'s ``reward_meaning`` ({"<value>": text}) keyed as the page prints a reward (``f"{v:g}"``)."""
    out = {}
    for key, text in (reward_meaning or {}).items():
        try:
            out[f"{float(key):g}"] = str(text)
        except ValueError:
            continue
    return out


def _projection_matrix(x: np.ndarray, mode: str) -> tuple[np.ndarray, np.ndarray] | None:
    """(mean (d,), W (d, c)) with ``(x - mean) @ W`` the coordinates :func:`project` plots (None for a 1-D state,
    plotted against the step): where the page draws the sliders' state in the learned view."""
    d = x.shape[1]
    if d == 1:
        return None
    if d <= 3:
        return np.zeros(d), np.eye(d)
    if mode == "first":
        return np.zeros(d), np.eye(d)[:, :3]
    mean = x.mean(axis=0)
    _, _, vt = np.linalg.svd(x - mean, full_matrices=False)
    return mean, vt[:3].T


def pack_arrays(arrays: dict) -> tuple[dict, str]:
    """({name: [byte offset, dtype, length]}, base64 of the gzip of the concatenated arrays, each at an offset that
    is a multiple of 8): the page's binary data, unpacked by ``viewer.js`` (``unpack``) into typed arrays."""
    parts, index, off = [], {}, 0
    for name, a in arrays.items():
        a = np.ascontiguousarray(a)
        if a.dtype.str not in _JS_TYPES:
            raise TypeError(f"pack_arrays: {name}: no typed array for {a.dtype}")
        pad = (-off) % 8
        parts.append(b"\0" * pad)
        off += pad
        index[name] = [off, a.dtype.str, int(a.size)]
        parts.append(a.tobytes())
        off += a.nbytes
    return index, base64.b64encode(gzip.compress(b"".join(parts), 6, mtime=0)).decode("ascii")


def unpack_arrays(index: dict, b64: str) -> dict[str, np.ndarray]:
    """The inverse of :func:`pack_arrays` (flat arrays)."""
    raw = gzip.decompress(base64.b64decode(b64))
    return {name: np.frombuffer(raw, dtype=np.dtype(dt), count=n, offset=off) for name, (off, dt, n) in index.items()}


def read_page(page: str) -> tuple[dict, dict[str, np.ndarray]]:
    """(the page's JSON data, its arrays) from a ``viewer.html`` string (for tests and tools)."""
    def block(name):
        return re.search(rf'<script type="[^"]+" id="{name}">(.*?)</script>', page, re.S).group(1)

    data = json.loads(block("viewer-data").replace("<\\/", "</"))
    return data, unpack_arrays(data["arrays"], block("viewer-arrays"))


def viewer_html(states, ground_truth, reward, episode, frames, *, step=None, val_mask=None, k: int = 5,
                title: str = "", gt_names=None, projection: str = "components", max_points: int = 20000,
                max_thumbs: int = 3000, thumb_size: int = 64, jpeg_quality: int = 80, reward_meaning=None,
                decoder: dict | None = None, info: dict | None = None) -> str:
    """The page (module docstring) as one HTML string.

    ``states`` (N, d) learned states, ``ground_truth`` (N, D), ``reward`` (N,), ``episode`` (N,), ``frames``
    (N, H, W, 3) uint8 (a memory map is fine: only the embedded frames are read); ``step`` (N,) the step within
    the sequence (default: the position in it); ``val_mask`` (N,) bool, the validation frames; ``k``: the
    neighbours highlighted (as the KNN-MSE's k); ``gt_names``: the ground-truth axes' names; ``reward_meaning``:
    ``dataset.json``'s ({"<value>": text}), the legend's labels; ``decoder``: the run's decoder
    (:func:`srl.report.decoder_export.export_decoder`), for the latent traversal (without one the traversal shows
    the nearest frame). ``info``, when given, is filled with what was embedded (counts, strides, projection) and
    the bytes of each part of the page."""
    states = np.asarray(states, dtype=np.float64)
    gt = np.asarray(ground_truth, dtype=np.float64)
    if gt.ndim == 1:
        gt = gt[:, None]
    states = states[:, None] if states.ndim == 1 else states
    reward = np.asarray(reward, dtype=np.float64).reshape(-1)
    episode = np.asarray(episode).reshape(-1)
    n = len(states)
    if not (len(gt) == len(reward) == len(episode) == len(frames) == n):
        raise ValueError("states, ground truth, reward, episode and frames must have one row per frame: "
                         f"{len(states)}, {len(gt)}, {len(reward)}, {len(episode)}, {len(frames)}")
    if n < 2:
        raise ValueError(f"need at least 2 frames, got {n}")
    step = positions_in_sequence(episode) if step is None else np.asarray(step).reshape(-1)
    gt_names = list(gt_names) if gt_names is not None else [f"gt{i + 1}" for i in range(gt.shape[1])]
    d = states.shape[1]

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
    views = _views([learned, gview], [axes_l, axes_g], titles)

    rules = []
    if stride > 1:
        rules.append(f"{m} of {n} frames plotted: every {ordinal(stride)} frame of each sequence "
                     f"(at most ~{max_points})")
    else:
        rules.append(f"all {n} frames plotted")
    if tstride > 1:
        rules.append(f"{len(thumb_rows)} frames embedded ({thumb_size} px JPEG): every {ordinal(tstride)} plotted "
                     "frame of each sequence; other points show the nearest embedded frame of their sequence")
    else:
        rules.append(f"every plotted frame embedded ({thumb_size} px JPEG)")
    sliders = d <= MAX_SLIDERS
    arrays = {"learned": learned.astype("<f4"), "gview": gview.astype("<f4"), "gt": g.astype("<f4"),
              "episode": ep.astype("<i4"), "step": st.astype("<i4"), "reward": r.astype("<f4"),
              "index": keep.astype("<i4"), "nn": nn.astype("<u2" if m < 65536 else "<i4"),
              "thumb_of": thumb_of.astype("<i4"), "thumb_index": keep[thumb_rows].astype("<i4"),
              "thumb_step": st[thumb_rows].astype("<i4")}
    if gt.shape[1] in (2, 3):  # the ground-truth view is the ground truth itself: written once
        del arrays["gview"]
    if val_mask is not None:
        arrays["val"] = np.asarray(val_mask)[keep].astype("u1")
    traverse = None
    if sliders:
        arrays["states"] = s.astype("<f4")
        if d in (2, 3):  # the learned view is the states themselves: written once
            del arrays["learned"]
        proj = _projection_matrix(s, projection)
        if proj is not None:
            arrays["proj_mean"], arrays["proj_w"] = proj[0].astype("<f4"), proj[1].astype("<f4")
        traverse = {"lo": states.min(axis=0).tolist(), "hi": states.max(axis=0).tolist(),
                    "decoder": None if decoder is None else decoder["spec"]}
        if decoder is not None:
            arrays.update({f"dec_{key}": v.astype(v.dtype.newbyteorder("<")) for key, v in decoder["arrays"].items()})
    index, blob = pack_arrays(arrays)
    data = {
        "n": int(m), "n_total": int(n), "k": int(kk), "d": int(d), "D": int(gt.shape[1]),
        "views": views, "gt_names": gt_names, "knn_mse": float(sq.mean()),
        "thumb_size": int(thumb_size), "atlas_cols": ATLAS_COLS, "n_sheets": len(sheets), "arrays": index,
        "has_val": val_mask is not None, "traverse": traverse,
        "reward_colors": {f"{key:g}": c for key, c in REWARD_COLORS.items()}, "other_reward": OTHER_REWARD,
        "reward_labels": _reward_labels(reward_meaning), "sequence_colors": SEQUENCE_COLORS, "viridis": VIRIDIS,
    }
    data_json = json.dumps(data).replace("</", "<\\/")
    sheets_html = "".join(f'<img id="viewer-sheet-{i}" class="sheet" alt="" src="{u}">' for i, u in enumerate(sheets))
    head_title = html.escape(f"{title} - state-space viewer" if title else "state-space viewer")
    traverse_what = ("no traversal: the states have more than "
                     f"{MAX_SLIDERS} dimensions" if not sliders else
                     "the run's decoder, run in the page (int8 weights), beside the nearest frame" if decoder else
                     "no decoder in this run: the nearest frame")
    page = string.Template(_PAGE.read_text(encoding="utf-8")).substitute(
        title=head_title, heading=html.escape(title or "state-space viewer"),
        summary=html.escape(f"learned: {what_l}; ground truth: {', '.join(gt_names)}; "
                            f"click a point: its k = {kk} nearest neighbours in learned space (KNN-MSE's k); "
                            + "; ".join(rules) + "."),
        traverse=html.escape(traverse_what), data=data_json, arrays=blob, sheets=sheets_html,
        script=_SCRIPT.read_text(encoding="utf-8").replace("</script", "<\\/script"))
    if info is not None:
        dec_bytes = 0 if decoder is None or not sliders else sum(v.nbytes for v in decoder["arrays"].values())
        info.update({"frames": n, "plotted": m, "point_stride": stride, "embedded_frames": len(thumb_rows),
                     "thumb_stride": tstride, "k": kk, "projection": what_l, "sheets": len(sheets),
                     "traversal": traverse_what,
                     "bytes": {"page": len(page), "frames (JPEG, base64)": len(sheets_html),
                               "arrays (gzip, base64)": len(blob), "decoder weights (raw, in the arrays)": dec_bytes,
                               "the rest (script, HTML, view descriptions)": len(page) - len(sheets_html)
                               - len(blob)}})
    return page


def write_viewer(path, *args, **kwargs) -> Path:
    """:func:`viewer_html` written to ``path`` (its folder created); returns the path."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    write_text(path, viewer_html(*args, **kwargs), "the viewer page")
    return path


_HERE = Path(__file__).resolve().parent
_PAGE = _HERE / "viewer_page.html"  # the page (string.Template: $title, $summary, $data, ...)
_SCRIPT = _HERE / "viewer.js"  # the page's script: unzips the arrays, draws the views, links them
