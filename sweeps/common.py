"""What ``sweeps.run`` (table sweeps) and ``sweeps.rl_run`` (RL sweeps) share: the project's folders, the user's
error and the selection of seeds and columns. Imports nothing heavy (no torch, Hydra or matplotlib), so that
``python -m sweeps.run status`` stays fast."""

from __future__ import annotations

import functools
import subprocess
import sys
from pathlib import Path

from sweeps.stopping import catch_stops, restore

SWEEPS = Path(__file__).resolve().parent
ROOT = SWEEPS.parent
CONF = ROOT / "conf"


def search_dirs(overrides: list[str] | tuple[str, ...] = ()) -> list[Path]:
    """The config folders besides ``conf/`` that a ``hydra.searchpath=[file://DIR,...]`` override among ``overrides``
    names (Hydra looks for config groups there too: a column's yaml kept outside the project)."""
    out = []
    for o in overrides:
        key, _, value = o.lstrip("+~").partition("=")
        if key == "hydra.searchpath":
            for item in value.strip("[]").split(","):
                item = item.strip().strip("'\"")
                if item.startswith("file://"):
                    out.append(Path(item[len("file://"):]))
    return out


def column_file(column: str, overrides: list[str] | tuple[str, ...] = ()) -> Path | None:
    """``experiment/cols/<column>.yaml`` in ``conf/`` or a folder of :func:`search_dirs` (the first found), None
    when there is none."""
    for folder in (CONF, *search_dirs(overrides)):
        path = folder / "experiment" / "cols" / f"{column}.yaml"
        if path.exists():
            return path
    return None


def column_method(column: str, overrides: list[str] | tuple[str, ...] = ()) -> str | None:
    """The ``method.name`` a table column runs (``conf/experiment/cols/<column>.yaml``'s ``override /method``, or
    ``method.name``), None for a column with no file (text only: nothing is composed)."""
    path = column_file(column, overrides)
    if path is None:
        return None
    for line in path.read_text().splitlines():
        text = line.split("#", 1)[0].strip()
        if text.startswith("- override /method:"):
            return text.split(":", 1)[1].strip()
    return None


def floor_column(columns: list[dict]) -> str | None:
    """The definition's floor column (``floor: true``: the ground truth itself, every KNN-MSE ratio's denominator),
    None when it has none."""
    return next((c["column"] for c in columns if c.get("floor")), None)


class SweepError(Exception):
    """The user's mistake (an unknown definition, column or option, a config that does not compose, a rerun whose
    config changed): ``sweeps.run`` prints one line ``sweeps.run: error: ...`` and exits 2."""


def int_option(opts: dict, key: str, default: int | None = None) -> int | None:
    """``opts[key]`` as an integer (``default`` when absent or empty); anything else is the user's error."""
    value = opts.get(key)
    if value in (None, ""):
        return default
    try:
        return int(value)
    except ValueError:
        raise SweepError(f"{key}={value}: expected an integer") from None


def definition_path(name: str) -> Path:
    """A sweep definition: ``name`` as a path to a .yaml, else ``sweeps/<name>.yaml``; unknown: a SweepError."""
    path = Path(name)
    if not (path.suffix in (".yaml", ".yml") and path.exists()):
        path = SWEEPS / f"{name}.yaml"
    if not path.exists():
        known = ", ".join(sorted(p.stem for p in SWEEPS.glob("*.yaml")))
        raise SweepError(f"no sweep definition {name!r} (known: {known}; or a path to a .yaml)")
    return path


def int_list(key: str, text: str) -> list[int]:
    """``0,1,2`` as a list of integers; anything else is the user's error, named by its key."""
    try:
        values = [int(s) for s in text.split(",")]
    except ValueError:
        raise SweepError(f"{key}={text}: expected comma-separated integers, e.g. {key}=0,1,2") from None
    return values


def select(d: dict, opts: dict) -> tuple[list[int], list[dict]]:
    """The seeds (``seeds=`` or the definition's) and columns (``columns=``, in the definition's order) to run."""
    seeds = int_list("seeds", opts["seeds"]) if opts.get("seeds") else [int(s) for s in d["seeds"]]
    if len(set(seeds)) != len(seeds):
        raise SweepError(f"seeds={opts.get('seeds')}: a seed is given twice")
    columns = d["columns"]
    if opts.get("columns"):
        wanted = opts["columns"].split(",")
        unknown = set(wanted) - {c["column"] for c in columns}
        if unknown:
            raise SweepError(f"columns not in {d['name']}: {', '.join(sorted(unknown))}")
        columns = [c for c in columns if c["column"] in wanted]
    return seeds, columns


def split_options(argv: list[str], options: tuple[str, ...]) -> tuple[dict, list[str]]:
    """``key=value`` arguments whose key is one of ``options`` (a dict), and the rest, in order (Hydra overrides for
    the jobs). A word that is neither (no ``=``, not Hydra's ``~key``) is refused in one line: Hydra would refuse it
    only in the first job, after the sweep had started (``benchmark status`` for ``status sweep_dir=DIR``)."""
    opts, extra = {}, []
    for a in argv:
        key, sep, value = a.partition("=")
        if sep and key in options:
            opts[key] = value
        elif sep or a.startswith("~"):
            extra.append(a)
        else:
            hint = " (the state of a sweep: python -m sweeps.run status sweep_dir=DIR)" if a == "status" else ""
            raise SweepError(f"{a!r}: not key=value (an option: {', '.join(options)}; else a Hydra override for "
                             f"the jobs){hint}")
    return opts, extra


def rerun_option(opts: dict) -> str:
    """``rerun=``: ``none`` (default: a job whose config changed stops the sweep), ``changed`` (rerun those jobs
    with the new config, replacing their results) or ``all`` (rerun every job)."""
    value = opts.get("rerun") or "none"
    if value not in ("none", "changed", "all"):
        raise SweepError(f"rerun={value}: expected none, changed or all")
    return value


def user_errors(*kinds: type[Exception]):
    """Decorate a sweep kind's entry point: a :class:`SweepError` (or one of ``kinds``) is the user's mistake, one
    line ``sweeps.run: error: ...`` on stderr and exit status 2, no traceback."""
    def wrap(fn):
        @functools.wraps(fn)
        def run(*args, **kwargs) -> int:
            try:
                return fn(*args, **kwargs)
            except (SweepError, *kinds) as e:
                print(f"sweeps.run: error: {e}", file=sys.stderr, flush=True)
                return 2
        return run
    return wrap


def record_stop(manifest: dict, path: Path, rc: int, tag: str, where: str) -> int:
    """A part stopped by a signal (exit status ``rc`` = 128 + n): the manifest at ``path`` records it, one line says
    where and that the same command resumes; returns ``rc``."""
    from srl.files import write_json  # lazy: the atomic writer, only when a part stopped

    manifest.update(stopped=f"signal {rc - 128}")
    write_json(path, manifest)
    print(f"[{tag}] stopped {where}; run the same command again to resume", flush=True)
    return rc


def run_part(module: str, args: list[str]) -> int:
    """``python -m <module> <args>`` (one level of a ladder, one part of a benchmark) in a session of its own; a
    stop signal here (``sweeps.stopping``) goes on to it (the first one stops its jobs and records them; it ignores
    the others), and its exit status comes back."""
    proc = subprocess.Popen([sys.executable, "-m", module, *args], start_new_session=True)

    def forward(signum, _frame):
        if proc.poll() is None:
            proc.send_signal(signum)

    handlers = catch_stops(forward)
    try:
        return proc.wait()
    finally:
        restore(handlers)
