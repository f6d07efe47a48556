"""The learning-curve figure of an RL sweep from its job folders' own files (matplotlib, Agg; no torch, no
stable-baselines3), written by ``sweeps.rl_run`` as ``<sweep dir>/rl-learning_curves.png``:

two panels, success rate and mean return against environment steps, one line per column (the mean over
seeds, the band from the lowest to the highest seed), and the final fixed evaluation of ``rl.json`` as a
diamond at the column's last step. The curve of a job is the fixed evaluation during training (``rl.json``
``curve``, with ``eval.every_steps`` set) when every ok job has one, else the training rollouts' own values
from ``logs/progress.csv`` (``rollout/success_rate``, ``rollout/ep_rew_mean``: stochastic policy, the last
100 episodes, per PPO update). The source is named in the title.

    python -m sweeps.rl_figures <RL sweep folder>      # -> <folder>/rl-learning_curves.png
"""

from __future__ import annotations

import argparse
import csv
import json
import sys
from pathlib import Path

import numpy as np

from sweeps.figures import _colors, _float, _one_line, _save, plt

PANELS = (("success_rate", "success rate"), ("mean_return", "mean return"))
ROLLOUT = {"success_rate": "rollout/success_rate", "mean_return": "rollout/ep_rew_mean"}


def read_progress(job_dir: str | Path) -> list[dict]:
    """[{steps, success_rate, mean_return}] of a job's ``logs/progress.csv`` (rows with both values only)."""
    path = Path(job_dir) / "logs" / "progress.csv"
    if not path.exists():
        return []
    out = []
    with open(path, newline="") as f:
        for row in csv.DictReader(f):
            steps = _float(row.get("time/total_timesteps"))
            vals = {k: _float(row.get(v)) for k, v in ROLLOUT.items()}
            if steps is not None and None not in vals.values():
                out.append({"steps": int(steps), **vals})
    return out


def ok_jobs(sweep_dir: str | Path) -> list[dict]:
    """The ok ``rl.json`` records under the folder, each with its ``dir``."""
    out = []
    for path in sorted(Path(sweep_dir).rglob("rl.json")):
        rl = json.loads(path.read_text())
        if rl.get("status") == "ok":
            out.append({**rl, "dir": str(path.parent)})
    return out


def curves(jobs: list[dict]) -> tuple[dict, str]:
    """({column: {seed: [points]}}, source): the evaluation curves when every job has two points or more."""
    source = "eval" if jobs and all(len(j.get("curve") or []) >= 2 for j in jobs) else "rollout"
    out: dict = {}
    for j in jobs:
        points = j["curve"] if source == "eval" else read_progress(j["dir"])
        if points:
            out.setdefault(j["column"], {})[int(j["seed"])] = points
    return out, source


def learning_curves_figure(jobs: list[dict], out: str | Path, order: list[str] | None = None,
                           title: str = "") -> Path | None:
    data, source = curves(jobs)
    if not data:
        return None
    columns = [c for c in (order or []) if c in data] + [c for c in data if c not in (order or [])]
    colors = _colors(columns)
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.6 + 0.22 * ((len(columns) + 1) // 2)))
    for ax, (metric, name) in zip(axes, PANELS, strict=True):
        for col in columns:
            seeds = data[col]
            steps = sorted({p["steps"] for pts in seeds.values() for p in pts})
            vals = [[p[metric] for pts in seeds.values() for p in pts if p["steps"] == s] for s in steps]
            mean = np.array([np.mean(v) for v in vals])
            ax.plot(steps, mean, "-", lw=1.5, color=colors[col],
                    label=f"{_one_line(col)} ({len(seeds)} seed{'s' if len(seeds) > 1 else ''})")
            if len(seeds) > 1:
                ax.fill_between(steps, [min(v) for v in vals], [max(v) for v in vals], color=colors[col],
                                alpha=0.2, lw=0)
            final = [j for j in jobs if j["column"] == col]
            ax.plot([np.mean([j["budget"]["steps_done"] for j in final])], [np.mean([j[metric] for j in final])],
                    "D", color=colors[col], ms=6, mec="black", mew=0.6)
        if metric == "success_rate":
            ax.set_ylim(-0.03, 1.03)
        ax.set_xlabel("environment steps")
        ax.set_ylabel(name)
        ax.grid(True, alpha=0.3)
    several = any(len(s) > 1 for s in data.values())
    what = ("fixed evaluation during training (rl.json curve, deterministic policy)" if source == "eval" else
            "training rollouts (logs/progress.csv: last 100 episodes, stochastic policy)")
    note = f"{what}; " + ("lines: mean over seeds, band: lowest to highest seed" if several else "one seed per line")
    fig.suptitle((title + "\n" if title else "") + note + "; ◆: final fixed evaluation (rl.json)", fontsize=9)
    handles, labels = axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, fontsize=8, loc="lower center", ncol=min(5, len(columns)), frameon=False)
    fig.tight_layout(rect=(0, 0.08 + 0.03 * ((len(columns) - 1) // 5), 1, 1))
    return _save(fig, out)


def sweep_figure(sweep_dir: str | Path, order: list[str] | None = None, title: str = "") -> Path | None:
    """``<sweep dir>/rl-learning_curves.png`` (None when no ok job has a curve)."""
    return learning_curves_figure(ok_jobs(sweep_dir), Path(sweep_dir) / "rl-learning_curves.png", order, title)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python -m sweeps.rl_figures", description=__doc__.split("\n\n")[0])
    p.add_argument("folder")
    args = p.parse_args(argv)
    folder = Path(args.folder)
    if not folder.is_dir():
        p.error(f"{folder}: no such folder")
    manifest = folder / "sweep.json"
    order = json.loads(manifest.read_text()).get("columns") if manifest.exists() else None
    out = sweep_figure(folder, order=[c for c in order or [] if isinstance(c, str)])
    print(f"written {out}" if out else f"{folder}: no ok RL job with a curve")
    return 0 if out else 1


if __name__ == "__main__":
    sys.exit(main())
