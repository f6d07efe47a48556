"""Severity ladders: one table sweep per level of a scene knob, the same columns and seeds at every level.

    python -m sweeps.run ladder_static profile=cpu seeds=0,1,2 [levels=0,1] [columns=a,b] [jobs=2] [hydra overrides]
    python -m sweeps.run status sweep_dir=multirun/ladder_static-cpu-<time>    each level's jobs and the time left

A ladder definition (``sweeps/ladder_*.yaml``, ``kind: ladder``) is a table definition (``dataset``, ``columns``,
``seeds``, ``profiles``) plus ``knob`` (what the levels change, in words) and ``levels``: a list of ``{level: int,
value: number, scene_kwargs: {...}, reuse: N}``. Level ``k`` records its own dataset, the preset ``dataset`` with
``scene_kwargs`` (``sim/scenes/arm.py``'s severity knobs), into ``<data_root>/<ladder>-L<k>-<size>px``, and runs
as a table sweep of its own (``sweeps.run`` on a definition written to ``<sweep dir>/L<k>.yaml``, folder
``<sweep dir>/L<k>``: resumable, locked and checked like any table sweep). The levels run one after the other.

``reuse: N`` marks a level whose scene is table N's dataset (e.g. the static ladder's level 4 = dataset 3). The
committed rows of ``docs/results/tableN-<profile>.csv`` (and its pieces) stand in for that level's columns, on the
seeds they have, once the level's columns rebuilt from the frames alone (:func:`reuse_check_columns`: pixels, PCA; no
training) give the committed values again (relative difference ≤ :data:`REUSE_TOLERANCE`): the frames are
then the ones the committed table saw (its rows predate recorded data checksums). Only the columns the committed
table lacks run at that level. When the check fails, every column runs there, and the ladder says so.

Options besides the table sweep's (``profile``, ``seeds``, ``columns``, ``jobs``, ``threads``, ``launcher``,
``runner``, ``data_root``, ``rerun``, ``dry_run``: given to every level): ``levels=0,2`` (a subset),
``sweep_dir=DIR`` (the ladder's folder; default ``multirun/<ladder>-<profile>-<time>``), ``reuse=false`` (run every
column at every level). The same command resumes. Then ``sweeps.collect_ladder`` writes the ladder's long CSV
(one row per level, column, seed, split, metric), its markdown and its figure into the ladder folder.
"""

from __future__ import annotations

import json
import shlex
import subprocess
import sys
from datetime import datetime
from pathlib import Path

import yaml

from srl.files import write_json, write_text
from sweeps.common import (
    CONF,
    ROOT,
    SweepError,
    column_method,
    int_list,
    record_stop,
    run_part,
    select,
    split_options,
    user_errors,
)
from sweeps.lock import SweepLock
from sweeps.rows import read_rows
from sweeps.status import status_lines as table_status

LEVEL_OPTIONS = ("profile", "seeds", "jobs", "threads", "launcher", "runner", "data_root", "rerun", "dry_run")
OPTIONS = (*LEVEL_OPTIONS, "columns", "levels", "sweep_dir", "reuse", "tables")
MANIFEST = "ladder.json"
RESULTS = ROOT / "docs" / "results"
REUSE_TOLERANCE = 1e-6


def reuse_check_columns(columns: list[dict]) -> list[dict]:
    """The columns whose method is rebuilt from the frames alone (``refit`` in the method registry: no training, no
    random weights): their values at a level equal the committed table's exactly when the frames are the same."""
    from srl.methods import (
        METHODS,  # lazy: torch, only when a ladder reuses a committed table
    )

    return [c for c in columns if (m := METHODS.get(column_method(c["column"]) or "")) is not None and m.refit]


def level_name(level: int) -> str:
    return f"L{int(level)}"


def load_ladder(path: Path) -> dict:
    """The ladder definition at ``path``, checked; a problem is a one-line :class:`SweepError` naming the file."""
    d = yaml.safe_load(Path(path).read_text()) or {}
    for key in ("dataset", "columns", "seeds", "profiles", "levels", "knob"):
        if key not in d:
            raise SweepError(f"{path}: missing key {key!r}")
    d.setdefault("name", Path(path).stem)
    d["path"] = str(path)
    d["columns"] = [c if isinstance(c, dict) else {"column": c, "paper": None} for c in d["columns"]]
    for c in d["columns"]:
        if not (CONF / "experiment" / "cols" / f"{c['column']}.yaml").exists():
            raise SweepError(f"{path}: column {c['column']!r} has no conf/experiment/cols/{c['column']}.yaml")
    seen = set()
    for lv in d["levels"]:
        if not isinstance(lv, dict) or "level" not in lv or "value" not in lv:
            raise SweepError(f"{path}: every level needs `level` (an integer) and `value` (the knob's value): {lv!r}")
        if lv["level"] in seen:
            raise SweepError(f"{path}: level {lv['level']} is given twice")
        seen.add(lv["level"])
        lv.setdefault("scene_kwargs", {})
        lv.setdefault("reuse", None)
    return d


def scene_overrides(d: dict, lv: dict) -> list[str]:
    """The Hydra overrides that make level ``lv``'s dataset: its own folder and the knob's scene_kwargs."""
    out = [f"dataset.dir=${{data_root}}/{d['name']}-{level_name(lv['level'])}-${{image_size}}px"]
    for key, value in sorted(lv["scene_kwargs"].items()):
        out.append(f"+dataset.scene_kwargs.{key}={json.dumps(value)}")
    return out


def level_definition(d: dict, lv: dict, columns: list[dict]) -> dict:
    """Level ``lv`` as a table definition (``sweeps.run``'s format)."""
    return {"name": f"{d['name']}-{level_name(lv['level'])}", "table": None, "dataset": d["dataset"],
            "columns": columns, "seeds": d["seeds"], "profiles": d["profiles"],
            "overrides": [*d.get("overrides", []), *scene_overrides(d, lv)],
            "ladder": {"name": d["name"], "level": lv["level"], "value": lv["value"], "knob": d["knob"],
                       "scene_kwargs": lv["scene_kwargs"]}}


def committed_rows(table: int, profile: str, results: Path | None = None) -> tuple[list[dict], list[str]]:
    """The committed long rows of table ``table`` under ``profile`` (``tableN-<profile>.csv`` and its pieces, in
    ``results``, default :data:`RESULTS`) and the files they came from."""
    results = Path(results or RESULTS)
    files = sorted(results.glob(f"table{table}-{profile}*.csv"))
    files = [f for f in files if f.stem == f"table{table}-{profile}" or f.stem.startswith(f"table{table}-{profile}-")]
    rows = []
    for f in files:
        rows += [dict(r, source=f.name) for r in read_rows(f)]
    return rows, [f.name for f in files]


def reuse_check(level_rows: list[dict], committed: list[dict], seeds: list[int],
                check: list[str]) -> tuple[bool, list[str]]:
    """Whether the level's ``check`` columns give the committed values (every split's ``knn_mse``, each seed), and
    one line per comparison."""
    def values(rows):
        return {(r["column"], r["seed"], r["split"]): r["value"] for r in rows
                if r["column"] in check and r["metric"] == "knn_mse" and r["seed"] in seeds}

    now, then = values(level_rows), values(committed)
    lines = []
    ok = bool(check) and all(any(k[:2] == (c, s) for k in now) for c in check for s in seeds)  # each column and seed
    for key in sorted(set(now) | set(then)):
        a, b = now.get(key), then.get(key)
        same = a is not None and b is not None and abs(a - b) <= REUSE_TOLERANCE * max(abs(b), 1e-12)
        ok = ok and same
        lines.append(f"{key[0]} seed {key[1]} {key[2]}: here {a}, committed {b}: {'same' if same else 'DIFFERENT'}")
    return ok, lines


@user_errors()
def ladder_sweep(path: Path, argv: list[str]) -> int:
    d = load_ladder(path)
    opts, extra = split_options(argv, OPTIONS)
    profile = opts.get("profile", "cpu")
    if profile not in d["profiles"]:
        raise SweepError(f"{d['name']} has no profile {profile!r} (has {', '.join(d['profiles'])})")
    seeds, columns = select(d, opts)
    levels = d["levels"]
    if opts.get("levels"):
        wanted = int_list("levels", opts["levels"])
        unknown = set(wanted) - {lv["level"] for lv in levels}
        if unknown:
            raise SweepError(f"levels not in {d['name']}: {', '.join(map(str, sorted(unknown)))}")
        levels = [lv for lv in levels if lv["level"] in wanted]
    reuse = opts.get("reuse", "true").lower() not in ("0", "false", "no")
    tables = Path(opts.get("tables") or RESULTS).resolve()
    dry = opts.get("dry_run", "false").lower() in ("1", "true", "yes")
    stamp = datetime.now().strftime("%Y-%m-%d_%H-%M-%S")
    root = Path(opts.get("sweep_dir") or ROOT / "multirun" / f"{d['name']}-{profile}-{stamp}").resolve()
    passed = [f"{k}={opts[k]}" for k in LEVEL_OPTIONS if k in opts and k != "seeds"]
    with SweepLock(root, "python -m sweeps.run " + shlex.join([str(path), *argv])) as lock:
        note = lock.acquire()
        if note:
            print(f"[ladder] {root}: {note}", flush=True)
        manifest_path = root / MANIFEST
        manifest = json.loads(manifest_path.read_text()) if manifest_path.is_file() else {}
        if manifest and (manifest.get("name"), manifest.get("profile")) != (d["name"], profile):
            raise SweepError(f"sweep_dir={root}: holds the ladder {manifest.get('name')!r} (profile "
                             f"{manifest.get('profile')!r}), not {d['name']!r} ({profile!r}); use another sweep_dir")
        manifest.update(kind="ladder", name=d["name"], knob=d["knob"], dataset=d["dataset"], profile=profile,
                        definition=d["path"], columns=columns, seeds=seeds,
                        levels={**manifest.get("levels", {})},
                        command="python -m sweeps.run " + shlex.join([d["name"], *argv]))
        manifest.setdefault("started", datetime.now().isoformat(timespec="seconds"))
        write_json(manifest_path, manifest)
        names = [c["column"] for c in columns]
        print(f"[ladder] {d['name']} ({d['knob']}; {d['dataset']}, profile {profile}): {len(levels)} levels x "
              f"{len(columns)} columns x {len(seeds)} seeds; folder {root}", flush=True)
        worst = 0
        for lv in levels:
            name = level_name(lv["level"])
            entry = {"level": lv["level"], "value": lv["value"], "scene_kwargs": lv["scene_kwargs"], "pieces": [],
                     "reused": None}
            committed, files = ([], [])
            if reuse and lv["reuse"] is not None:
                committed, files = committed_rows(int(lv["reuse"]), profile, tables)
            have = {c for c in names if all(any(r["column"] == c and r["seed"] == s for r in committed)
                                             for s in seeds)}
            check = []
            if have:  # the frames-only columns (whether asked for or not: they cost seconds) + what the table lacks
                check = reuse_check_columns(d["columns"])
                if not check:
                    raise SweepError(f"{d['path']}: a level with `reuse` needs a column rebuilt from the frames alone "
                                     "(e.g. pixels), to check that its frames are the committed table's")
                first = check + [c for c in columns if c["column"] not in have and c not in check]
                columns_here = columns
            else:
                first = columns_here = columns
            pieces = [(name, first)]
            for piece, cols in pieces:  # a failed reuse check appends the level's other columns as a second piece
                if not cols:
                    continue
                ldef = level_definition(d, lv, cols)
                ydef = root / f"{piece}.yaml"
                write_text(ydef, yaml.safe_dump(ldef, sort_keys=False))
                args = [str(ydef), f"sweep_dir={root / piece}", f"seeds={','.join(map(str, seeds))}", *passed,
                        *extra]
                print(f"[ladder] level {lv['level']} ({d['knob']} = {lv['value']}): {len(cols)} columns "
                      f"({', '.join(c['column'] for c in cols)}) -> {root / piece}", flush=True)
                rc = run_part("sweeps.run", args)
                entry["pieces"].append(piece)
                if rc >= 128:  # stopped: the same command resumes
                    manifest["levels"][name] = entry
                    return record_stop(manifest, manifest_path, rc, "ladder", f"at level {lv['level']}")
                worst = max(worst, rc)
                if dry or piece != name or not have:
                    continue
                results = root / piece / "results.csv"
                checked = [c["column"] for c in check]
                ok, lines = reuse_check(read_rows(results) if results.is_file() else [], committed, seeds, checked)
                for line in lines:
                    print(f"[ladder]   reuse check: {line}", flush=True)
                if ok:
                    reused = sorted(have - set(checked))
                    entry["reused"] = {"table": int(lv["reuse"]), "folder": str(tables), "files": files,
                                       "columns": reused, "seeds": seeds, "checked": checked}
                    print(f"[ladder] level {lv['level']}: the frames are table {lv['reuse']}'s: its committed rows "
                          f"({', '.join(files)}) stand in for {', '.join(reused)}", flush=True)
                else:
                    rest = [c for c in columns_here if c not in first]
                    print(f"[ladder] level {lv['level']}: the reuse check failed (above): running the other "
                          f"{len(rest)} columns here too", flush=True)
                    pieces.append((f"{name}-rest", rest))
            manifest["levels"][name] = entry
            write_json(manifest_path, manifest)
        manifest["finished"] = datetime.now().isoformat(timespec="seconds")
        write_json(manifest_path, manifest)
        if dry:
            return 0
        rc = subprocess.run([sys.executable, "-m", "sweeps.collect_ladder", str(root)]).returncode
        return worst or rc


def status_lines(root: Path) -> list[str]:
    """``status`` of a ladder folder: a line for the ladder, then each level's table-sweep status."""
    manifest = json.loads((root / MANIFEST).read_text())
    lines = [f"[status] ladder {manifest.get('name')} ({manifest.get('knob')}; profile {manifest.get('profile')}): "
             f"{len(manifest.get('levels', {}))} level(s) started"]
    for piece in sorted(p for p in root.iterdir() if (p / "sweep.json").is_file()):
        lines.append(f"[status] level folder {piece.name}:")
        lines += ["  " + x for x in table_status(piece)]
    return lines


def wall_time(root: Path) -> float:
    """The ladder's wall time so far (seconds): the sum over its level sweeps' runs (a resumed level counts each
    run, from its start to its end or stop, as its ``sweep.json`` records them)."""
    total = 0.0
    for sj in root.glob("*/sweep.json"):
        m = json.loads(sj.read_text())
        for run in [*m.get("earlier_runs", []), m]:
            try:
                total += (datetime.fromisoformat(run["finished"]) - datetime.fromisoformat(run["started"])
                          ).total_seconds()
            except (KeyError, TypeError, ValueError):
                continue  # not finished (running, or killed before it could record its end)
    return total
