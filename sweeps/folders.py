"""Reading sweep folders: which (column, seed) a job folder is, its status and metrics, and the manifests of
the pieces of one table. Files only (json, yaml): the collectors (``sweeps.collect``, ``sweeps.collect_rl``)
build on it."""

from __future__ import annotations

import json
from pathlib import Path

import yaml


def _overrides(job_dir: Path) -> list[str]:
    f = job_dir / ".hydra" / "overrides.yaml"
    try:
        return [str(x) for x in (yaml.safe_load(f.read_text()) or [])]
    except (OSError, yaml.YAMLError):
        return []


def job_key(job_dir: Path) -> tuple[str | None, int | None]:
    """(column, seed) of a job folder: from its overrides, else from its saved config."""
    column = seed = None
    for o in _overrides(job_dir):
        key, _, value = o.lstrip("+~").partition("=")
        if key == "experiment" and value.startswith("cols/"):
            column = value[len("cols/"):]
        elif key == "seed":
            try:
                seed = int(value)
            except ValueError:
                pass
    if column is None or seed is None:
        try:
            cfg = yaml.safe_load((job_dir / ".hydra" / "config.yaml").read_text()) or {}
        except (OSError, yaml.YAMLError):
            cfg = {}
        column = column or cfg.get("column")
        if seed is None and isinstance(cfg.get("seed"), int):
            seed = cfg["seed"]
    return column, seed


def read_job(job_dir: Path) -> dict:
    """{"dir", "column", "seed", "status": ok|failed|missing, "error", "metrics"}."""
    column, seed = job_key(job_dir)
    job = {"dir": str(job_dir), "column": column, "seed": seed, "status": "missing", "error": None,
           "metrics": None}
    path = job_dir / "metrics.json"
    if not path.exists():
        job["error"] = "no metrics.json (the job did not finish: see sweep.log and the job's train.log)"
        return job
    try:
        m = json.loads(path.read_text())
    except (OSError, ValueError) as e:
        job.update(status="failed", error=f"unreadable metrics.json: {e}")
        return job
    if m.get("status") == "ok":
        job.update(status="ok", metrics=m)
    else:
        job.update(status="failed", error=m.get("error") or f"metrics.json status {m.get('status')!r}")
    return job


def find_jobs(sweep_dirs: Path | list[Path]) -> list[dict]:
    sweep_dirs = [Path(sweep_dirs)] if isinstance(sweep_dirs, (str, Path)) else [Path(d) for d in sweep_dirs]
    dirs = sorted({p.parent.parent for d in sweep_dirs for p in d.glob("**/.hydra/overrides.yaml")}
                  - set(sweep_dirs))
    jobs = [read_job(d) for d in dirs]
    # the same (column, seed) twice (a rerun into the same folder, or in two pieces): the newest ok one wins
    rank = {"ok": 2, "failed": 1, "missing": 0}
    best: dict = {}
    for j in jobs:
        k = (j["column"], j["seed"])
        mtime = Path(j["dir"]).stat().st_mtime
        if k not in best or (rank[j["status"]], mtime) > (rank[best[k][0]["status"]], best[k][1]):
            best[k] = (j, mtime)
    return [v[0] for v in best.values()]


class CollectError(ValueError):
    """The user's: folders that are not pieces of one table (one line, no traceback)."""


MANIFEST_KEYS = ("name", "table", "dataset", "profile")  # what pieces of one table must agree on


def expected_jobs(manifest: dict) -> list[tuple[str, int]]:
    """The (column, seed) pairs a manifest expects: its ``expected`` list (``sweeps.run`` writes
    ``{"column", "seed"}`` records), else its columns × seeds."""
    if manifest.get("expected") is not None:
        return [(e["column"], e["seed"]) for e in manifest["expected"]]
    return [(c["column"], s) for c in manifest.get("columns", []) for s in manifest.get("seeds") or []]


def merge_manifests(manifests: list[dict]) -> dict:
    """One manifest for the pieces of one table (e.g. seeds 0-2 and 3-4 run as two sweeps): the same name,
    table, dataset and profile; columns in the first piece's order (then new ones); ``seeds`` the union;
    ``expected`` the (column, seed) pairs each piece expected, as ``sweeps.run`` writes them."""
    present = [m for m in manifests if m]
    if not present:
        return {}
    for key in MANIFEST_KEYS:
        values = {json.dumps(m.get(key)) for m in present}
        if len(values) > 1:
            raise CollectError(f"the sweep folders disagree on {key!r} ({', '.join(sorted(values))}): collect "
                               "only the pieces of one table")
    merged = {k: present[0].get(k) for k in MANIFEST_KEYS}
    merged["started"] = ", ".join(str(m.get("started", "?")) for m in present)
    columns, seeds, expected = [], [], []
    for m in present:
        for c in m.get("columns", []):
            if c["column"] not in {x["column"] for x in columns}:
                columns.append(dict(c))
        for s in m.get("seeds") or []:
            if s not in seeds:
                seeds.append(s)
        for column, seed in expected_jobs(m):
            if {"column": column, "seed": seed} not in expected:
                expected.append({"column": column, "seed": seed})
    merged.update(columns=columns, seeds=sorted(seeds), expected=expected)
    return merged
