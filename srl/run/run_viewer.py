"""``srl-viewer``: ``viewer.html`` for a finished run folder, on demand, from its ``states.npz`` and its dataset (no
re-evaluation: the states are the ones the run's evaluation wrote), with the run's decoder for the latent traversal
when it has one and keeps its checkpoint; and for a sweep folder, every job's viewer and one page, ``viewers.html``,
that links them (:func:`write_sweep_viewers`). Entry point: :func:`srl.run.cli.viewer_main`."""

from __future__ import annotations

import html
import json
import os
from pathlib import Path

import numpy as np

from sim.dataset_reader import load_dataset
from srl.errors import CheckpointError, user_error_message
from srl.report.decoder_export import module_decoder
from srl.report.viewer import write_viewer
from srl.run.run_folder import read_run

__all__ = ["write_run_viewer", "write_sweep_viewers", "job_folders"]


def write_run_viewer(target, out=None, decoder: bool = True, info: dict | None = None) -> Path:
    """Write the viewer of the run folder ``target`` to ``out`` (default ``<run>/viewer.html``); returns its path.
    ``decoder``: export the run's decoder for the traversal (read from its checkpoint; a run without one, or whose
    checkpoint is gone, gets the nearest-frame traversal). ``info`` is filled as :func:`srl.report.viewer.viewer_html`
    fills it, with ``decoder``: where the traversal's decoder came from, or why there is none."""
    folder = read_run(target)
    states_file = folder.path / "states.npz"
    if not states_file.exists():
        raise CheckpointError(f"{states_file}: missing; srl-evaluate {folder.path} writes it (and the viewer)")
    saved = np.load(states_file)
    data = load_dataset(folder.dataset_dir, verify_checksums=False)
    states = saved["states"]
    if len(states) != data.num_frames:
        raise CheckpointError(f"{states_file}: {len(states)} states but {data.num_frames} frames in "
                              f"{folder.dataset_dir}; not the dataset this run was evaluated on")
    export, why = None, "not asked for (--no-decoder)"
    if decoder:
        try:
            module = folder.load_module()
        except CheckpointError as exc:
            module, why = None, f"none: {exc}"
        else:
            export = module_decoder(module) if module is not None else None
            why = "the checkpoint's" if export is not None else f"none: this {folder.method.name} run has no decoder"
    meta = data.meta
    k = int(folder.metrics.get("k") or folder.cfg.get("knn_k", 5))
    own = {} if info is None else info
    path = write_viewer(Path(out) if out else folder.path / "viewer.html", states, saved["state"], saved["reward"],
                        saved["episode"], data.frames, step=data.arrays.get("step"),
                        val_mask=saved["val_mask"] if "val_mask" in saved else None, k=k,
                        title=f"{meta.get('name', 'dataset')}: {folder.method.name}",
                        gt_names=meta.get("state_names"), reward_meaning=meta.get("reward_meaning"),
                        decoder=export, info=own)
    own["decoder"] = why
    return path


def job_folders(sweep) -> list[Path]:
    """The run folders under ``sweep`` (any folder holding ``.hydra/config.yaml``), sorted."""
    sweep = Path(sweep)
    return sorted(p.parent.parent for p in sweep.rglob(".hydra/config.yaml") if p.parent.parent != sweep)


def _overrides(run: Path) -> str:
    f = run / ".hydra" / "overrides.yaml"
    if not f.exists():
        return ""
    import yaml  # lazy: PyYAML, only to label the sweep page's rows

    items = yaml.safe_load(f.read_text()) or []
    return " ".join(str(i) for i in items)


def write_sweep_viewers(sweep, force: bool = False, decoder: bool = True, log=print) -> Path:
    """Every job's viewer under the sweep folder ``sweep`` (written where missing, or all with ``force``) and
    ``<sweep>/viewers.html``: one row per job (its folder, overrides, method, validation KNN-MSE, a relative link to
    its viewer and the page's size, or why it has none). Returns the index's path."""
    sweep = Path(sweep)
    jobs = job_folders(sweep)
    if not jobs:
        raise CheckpointError(f"{sweep}: no run folder in it (none holds .hydra/config.yaml)")
    rows = []
    for run in jobs:
        page, note = run / "viewer.html", ""
        try:
            folder = read_run(run)
        except CheckpointError as exc:
            rows.append((os.path.relpath(run, sweep), "", "", "", None, 0, f"not readable: {exc}"))
            log(f"{run}: not readable: {exc}")
            continue
        if force or not page.exists():
            try:
                info = {}
                write_run_viewer(run, decoder=decoder, info=info)
                note = f"written now; decoder: {info['decoder']}"
            except Exception as exc:  # a user error (a missing file, a moved dataset): that job's row says it
                if user_error_message(exc) is None:
                    raise
                note = f"no viewer: {user_error_message(exc)}"
        knn = (folder.metrics.get("val") or {}).get("knn_mse")
        rows.append((os.path.relpath(run, sweep), _overrides(run), folder.method.name,
                     f"{knn:.4g}" if isinstance(knn, (int, float)) else "",
                     os.path.relpath(page, sweep).replace(os.sep, "/") if page.exists() else None,
                     page.stat().st_size if page.exists() else 0, note))
        log(f"{run}: {note or 'viewer.html kept'}")
    index = sweep / "viewers.html"
    index.write_text(sweep_index_html(sweep.name, rows), encoding="utf-8")
    return index


def sweep_index_html(name: str, rows) -> str:
    """The sweep page: a table of the jobs and links to their viewers (no script; opens offline)."""
    e = html.escape
    body = "".join(
        f"<tr><td>{e(job)}</td><td><code>{e(ov)}</code></td><td>{e(method)}</td><td>{e(knn)}</td><td>"
        + (f'<a href="{e(link)}">viewer.html</a> ({size / 1e6:.1f} MB)' if link else "")
        + f"</td><td>{e(note)}</td></tr>"
        for job, ov, method, knn, link, size, note in rows)
    return ("<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>" + e(name)
            + " - viewers</title><style>body{font-family:sans-serif;font-size:13px;margin:12px}"
            "table{border-collapse:collapse}td,th{border:1px solid #ccc;padding:3px 6px;text-align:left}</style>"
            "</head><body><h1>" + e(name) + ": the jobs' viewers</h1>"
            f"<p>{len(rows)} jobs; each link opens that job's self-contained viewer.html (written by "
            "<code>srl-viewer</code> or at the end of the job).</p><table><tr><th>job</th><th>overrides</th>"
            "<th>method</th><th>val KNN-MSE</th><th>viewer</th><th>note</th></tr>" + body
            + "</table></body></html>\n")


def describe(info: dict) -> str:
    """One line: what a written viewer holds and weighs."""
    b = info.get("bytes", {})
    return (f"{info.get('plotted')} points, {info.get('embedded_frames')} frames embedded; traversal: "
            f"{info.get('traversal')} (decoder: {info.get('decoder')}); {b.get('page', 0) / 1e6:.2f} MB: "
            + json.dumps({key: round(v / 1e6, 3) for key, v in b.items() if key != "page"}))
