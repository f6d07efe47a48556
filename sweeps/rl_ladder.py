"""RL under distraction (issue 37): an RL table at chosen points of the severity ladders, one after the other.

    python -m sweeps.run rl_ladders [seeds=0,1,2] [points=static-L0,static-L4] [columns=a,b] [total_steps=N]
        [ladder_static=DIR] [ladder_randomization=DIR] [jobs=N] [profile=cpu] [data_root=DIR] [sweep_dir=DIR]
        [rerun=none|changed|all] [dry_run=true] [srl-rl overrides ...]
    python -m sweeps.run status sweep_dir=DIR                 each point's jobs and the time left

A definition with ``kind: rl_ladder`` (``sweeps/rl_ladders.yaml``) is an RL table (``env``, ``columns``, ``seeds``,
``total_steps``, ``jobs``: ``sweeps.rl_run``'s format) plus ``points``: a list of ``{point: name, ladder: <ladder
definition>, level: k}``. Each point runs as an RL sweep of its own (a ``kind: rl`` definition written to
``<sweep dir>/<point>.yaml``, folder ``<sweep dir>/<point>``: locked, resumable, its ``status`` as any RL sweep's):

- the environment is the definition's ``env`` with the level's ``scene_kwargs`` (``+env.scene_kwargs.<key>=<value>``,
  the same knobs the level's dataset was generated with: ``srl.rl.job`` refuses an encoder of other scene options);
- the learned columns' encoders are the ladder's own runs at that level when ``<ladder>=DIR`` names the ladder's
  sweep folder (``python -m sweeps.run <ladder> sweep_dir=DIR``; its ``L<k>`` and ``L<k>-rest`` folders); the runs it
  lacks (a column the ladder has not, e.g. ``priors5_inverse``, or a level whose committed table rows stood in for
  the runs) are trained by stage 1 into ``<sweep dir>/<point>/representations``, on the level's own dataset
  (``<data_root>/<ladder>-L<k>-<size>px``, the ladder's: generated once, checksummed).

Then ``sweeps.collect_rl_ladder`` collects every point into one long CSV with a ``point`` field. Exit status: the
worst of the points' (1: a job failed or is missing; 2: the user's mistake, one line; 128 + n: stopped by signal
n, the same command resumes).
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
    definition_path,
    record_stop,
    run_part,
    split_options,
    user_errors,
)
from sweeps.ladder import level_definition, level_name, load_ladder
from sweeps.lock import SweepLock

MANIFEST = "rl_ladder.json"
#: the options read here; the rest of sweeps.rl_run's are given to every point's sweep
OWN = ("points", "sweep_dir", "seeds")
PASSED = ("columns", "total_steps", "jobs", "profile", "data_root", "rerun", "dry_run")


def load(path: Path) -> dict:
    """The definition at ``path``, checked; a problem is a one-line :class:`SweepError` naming the file."""
    d = yaml.safe_load(Path(path).read_text()) or {}
    for key in ("env", "columns", "seeds", "total_steps", "points"):
        if key not in d:
            raise SweepError(f"{path}: missing key {key!r}")
    d.setdefault("name", Path(path).stem)
    d.setdefault("overrides", [])
    d["path"] = str(path)
    if not (CONF / "env" / f"{d['env']}.yaml").exists():
        raise SweepError(f"{path}: env {d['env']!r} has no conf/env/{d['env']}.yaml")
    names = set()
    for p in d["points"]:
        if not isinstance(p, dict) or not {"point", "ladder", "level"} <= set(p):
            raise SweepError(f"{path}: every point needs `point` (a name), `ladder` and `level`: {p!r}")
        if p["point"] in names:
            raise SweepError(f"{path}: point {p['point']!r} is given twice")
        names.add(p["point"])
        ladder = load_ladder(definition_path(str(p["ladder"])))
        lv = next((lv for lv in ladder["levels"] if lv["level"] == p["level"]), None)
        if lv is None:
            raise SweepError(f"{path}: point {p['point']!r}: {p['ladder']} has no level {p['level']}")
        p["definition"], p["level_def"] = ladder, lv
    return d


def env_overrides(lv: dict) -> list[str]:
    """The srl-rl overrides that give the environment the level's scene options."""
    return [f"+env.scene_kwargs.{k}={json.dumps(v)}" for k, v in sorted(lv["scene_kwargs"].items())]


def point_definitions(d: dict, p: dict, root: Path, ladder_dirs: dict[str, str]) -> tuple[dict, dict]:
    """(the point's ``kind: rl`` definition, the table definition its stage 1 trains the missing encoders with)."""
    ladder, lv = p["definition"], p["level_def"]
    train = list(dict.fromkeys(c["train"] for c in d["columns"] if c.get("train")))
    reps = level_definition(ladder, lv, [{"column": c, "paper": None} for c in train])
    reps["name"] = f"{d['name']}-{p['point']}-representations"
    folder = ladder_dirs.get(ladder["name"])
    found_in = [str(Path(folder) / f"{level_name(lv['level'])}{suffix}") for suffix in ("", "-rest")] if folder else []
    rl = {"name": f"{d['name']}-{p['point']}", "kind": "rl", "env": d["env"], "total_steps": d["total_steps"],
          "jobs": d.get("jobs", 1), "columns": d["columns"], "seeds": d["seeds"],
          "representations": {"sweep": str(root / f"{p['point']}-representations.yaml"), "from": found_in,
                              "profile": d.get("profile", "cpu")},
          "overrides": [*d["overrides"], *env_overrides(lv)],
          "point": {"point": p["point"], "ladder": ladder["name"], "level": lv["level"], "value": lv["value"],
                    "knob": ladder["knob"], "scene_kwargs": lv["scene_kwargs"]}}
    return rl, reps


@user_errors()
def rl_ladder_sweep(path: Path, argv: list[str]) -> int:
    d = load(path)
    ladders = sorted({p["definition"]["name"] for p in d["points"]})
    opts, extra = split_options(argv, (*OWN, *PASSED, *ladders))
    points = d["points"]
    if opts.get("points"):
        wanted = opts["points"].split(",")
        unknown = set(wanted) - {p["point"] for p in points}
        if unknown:
            raise SweepError(f"points not in {d['name']}: {', '.join(sorted(unknown))} "
                             f"(has {', '.join(p['point'] for p in points)})")
        points = [p for p in points if p["point"] in wanted]
    ladder_dirs = {}
    for name in ladders:
        if opts.get(name):
            folder = Path(opts[name]).resolve()
            if not (folder / "ladder.json").is_file():
                raise SweepError(f"{name}={opts[name]}: not a ladder sweep folder (no ladder.json)")
            ladder_dirs[name] = str(folder)
    stamp = datetime.now().strftime("%Y-%m-%d_%H-%M-%S")
    root = Path(opts.get("sweep_dir") or ROOT / "multirun" / f"{d['name']}-{stamp}").resolve()
    seeds = opts.get("seeds") or ",".join(map(str, d["seeds"]))
    passed = [f"{k}={opts[k]}" for k in PASSED if k in opts]
    with SweepLock(root, "python -m sweeps.run " + shlex.join([str(path), *argv])) as lock:
        note = lock.acquire()
        if note:
            print(f"[rl-ladder] {root}: {note}", flush=True)
        manifest_path = root / MANIFEST
        manifest = json.loads(manifest_path.read_text()) if manifest_path.is_file() else {}
        manifest.update(kind="rl_ladder", name=d["name"], env=d["env"], definition=d["path"],
                        points=[{k: p[k] for k in ("point", "ladder", "level")} for p in d["points"]
                                if p in points or p["point"] in {q["point"] for q in manifest.get("points", [])}],
                        ladders=ladder_dirs, command="python -m sweeps.run " + shlex.join([d["name"], *argv]))
        manifest.setdefault("started", datetime.now().isoformat(timespec="seconds"))
        write_json(manifest_path, manifest)
        print(f"[rl-ladder] {d['name']} (env {d['env']}): {len(points)} points "
              f"({', '.join(p['point'] for p in points)}); folder {root}", flush=True)
        worst = 0
        for p in points:
            rl, reps = point_definitions(d, p, root, ladder_dirs)
            write_text(root / f"{p['point']}-representations.yaml", yaml.safe_dump(reps, sort_keys=False))
            ydef = root / f"{p['point']}.yaml"
            write_text(ydef, yaml.safe_dump(rl, sort_keys=False))
            lv = p["level_def"]
            print(f"[rl-ladder] point {p['point']}: {p['ladder']} level {lv['level']} ({rl['point']['knob']} = "
                  f"{lv['value']}; {', '.join(env_overrides(lv)) or 'no scene options'}) -> {root / p['point']}",
                  flush=True)
            rc = run_part("sweeps.run", [str(ydef), f"sweep_dir={root / p['point']}", f"seeds={seeds}", *passed,
                                         *extra])
            if rc >= 128:
                return record_stop(manifest, manifest_path, rc, "rl-ladder", f"at point {p['point']}")
            worst = max(worst, rc)
        manifest["finished"] = datetime.now().isoformat(timespec="seconds")
        write_json(manifest_path, manifest)
        if opts.get("dry_run", "false").lower() in ("1", "true", "yes"):
            return worst
        rc = subprocess.run([sys.executable, "-m", "sweeps.collect_rl_ladder", str(root)]).returncode
        return worst or rc


def status_lines(root: Path) -> list[str]:
    """``status`` of an RL-ladder folder: a line for it, then each point's RL-sweep status."""
    from sweeps.status import status_lines as sweep_status  # lazy: as sweeps.run's

    manifest = json.loads((root / MANIFEST).read_text())
    lines = [f"[status] RL ladder {manifest.get('name')} (env {manifest.get('env')}): "
             f"{len(manifest.get('points', []))} point(s)"]
    for p in manifest.get("points", []):
        folder = root / p["point"]
        lines.append(f"[status] point {p['point']} ({p['ladder']} level {p['level']}):")
        lines += ["  " + x for x in sweep_status(folder)] if (folder / "sweep.json").is_file() else ["  not started"]
    return lines
