"""The RL table sweep (``python -m sweeps.run rl_table2``, ``sweeps/rl_run.py``) through the real CLI: the dry
run's job list and manifest, a bad ``reuse=`` refused with one line, a failing job listed (exit 1), and the
smoke RL sweep end to end (stage 1 trains the learned column's representation, then the srl-rl jobs, the
collected CSV and the learning-curve figure), then a second sweep reusing its representations; SIGTERM to a
running RL sweep ends every process of it."""

from __future__ import annotations

import csv
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml

ROOT = Path(__file__).resolve().parent.parent
TINY = ["env.max_steps=8", "ppo.n_steps=32", "ppo.batch_size=64", "ppo.n_epochs=2", "eval.episodes=2"]


def _sweep(args: list[str], timeout: int = 600) -> subprocess.CompletedProcess:
    env = dict(os.environ, OMP_NUM_THREADS="1", WANDB_MODE="offline", PYTHONWARNINGS="ignore")
    return subprocess.run([sys.executable, "-m", "sweeps.run", *args], cwd=ROOT, env=env, capture_output=True,
                          text=True, timeout=timeout)


def _csv(path: Path) -> list[dict]:
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def test_dry_run_lists_the_jobs_and_writes_the_manifest(tmp_path):
    p = _sweep(["rl_table2", f"sweep_dir={tmp_path}", "dry_run=true"])
    assert p.returncode == 0, p.stderr
    m = json.loads((tmp_path / "sweep.json").read_text())
    zoo = ["inverse", "forward_inverse", "reward_inverse", "vae", "split_ae_inverse_reward", "priors5_inverse"]  # #19
    cols = ["ground_truth", "priors5", "autoencoder", "pixels", "random", *zoo]
    assert m["kind"] == "rl" and m["env"] == "static_button_distractors"
    assert m["total_steps"] == 81920 and m["jobs"] == 2
    assert m["columns"] == cols and m["seeds"] == [0, 1, 2]
    assert [(e["column"], e["seed"]) for e in m["expected"]] == [(c, s) for c in cols for s in range(3)]
    assert {(n["column"], n["seed"]) for n in m["representations"]["needed"]} == \
        {(c, s) for c in ("priors5_freeze3", "autoencoder", *zoo) for s in range(3)}
    assert f"python -m sweeps.run table2 columns=priors5_freeze3,autoencoder,{','.join(zoo)} seeds=0,1,2" in \
        m["representations"]["command"]
    jobs = [x for x in p.stdout.splitlines() if x.startswith("[rl-sweep] job ")]
    assert len(jobs) == 3 * len(cols)
    # listed (and run) seed by seed: every column of seed 0 first
    assert "obs=learned" in jobs[1] and "column=priors5" in jobs[1] and "run=<priors5_freeze3 seed 0>" in jobs[1]
    assert "obs=pixels" in jobs[3] and "seed=0" in jobs[3] and "total_steps=81920" in jobs[3]
    assert all("seed=0" in x for x in jobs[:len(cols)]) and all("seed=2" in x for x in jobs[2 * len(cols):])
    assert sorted(x.name for x in tmp_path.iterdir()) == [".sweep.lock", "sweep.json"]  # nothing launched

    sub = tmp_path / "sub"
    p = _sweep(["rl_table2", f"sweep_dir={sub}", "dry_run=true", "seeds=4", "columns=random,ground_truth",
                "total_steps=1000", "ppo.n_steps=64"])
    assert p.returncode == 0, p.stderr
    m = json.loads((sub / "sweep.json").read_text())
    assert [(e["column"], e["seed"]) for e in m["expected"]] == [("ground_truth", 4), ("random", 4)]
    assert m["representations"]["needed"] == [] and "stage 1" not in p.stdout
    assert all("total_steps=1000" in x and "ppo.n_steps=64" in x for x in p.stdout.splitlines() if " job " in x)


@pytest.mark.parametrize("case", ["empty", "nowhere", "column"])
def test_a_bad_reuse_or_column_is_one_line_and_exit_2(case, tmp_path):
    (tmp_path / "empty").mkdir()
    arg = {"empty": f"reuse={tmp_path / 'empty'}", "nowhere": f"reuse={tmp_path / 'nowhere'}",
           "column": "columns=ground_truth,nope"}[case]
    p = _sweep(["rl_table2", arg, f"sweep_dir={tmp_path / 'sweep'}"], timeout=120)
    assert p.returncode == 2
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("sweeps.run: error: "), p.stderr
    expect = {"empty": "no ok srl-train run of priors5_freeze3 seed 0", "nowhere": "no such folder",
              "column": "columns not in rl_table2: nope"}[case]
    assert expect in lines[0]
    assert not (tmp_path / "sweep").exists()  # refused before any work


@pytest.mark.slow  # tens of seconds on 2 cores: keeps the default suite under ~10 min (`make test-slow` runs it)
def test_a_failing_job_is_listed_and_the_others_run(tmp_path):
    definition = tmp_path / "broken_rl.yaml"
    definition.write_text(yaml.safe_dump({
        "name": "broken_rl", "kind": "rl", "env": "static_button_distractors", "total_steps": 128, "seeds": [0],
        "columns": [{"column": "ground_truth", "obs": "ground_truth"},
                    {"column": "random", "obs": "random", "overrides": ["n_envs=0"]}],  # refused by srl-rl
        "overrides": TINY}))
    sweep = tmp_path / "sweep"
    p = _sweep([str(definition), f"sweep_dir={sweep}"])
    assert p.returncode == 1, p.stdout[-3000:] + p.stderr[-3000:]
    assert "[rl-sweep] job 1/2 ok: ground_truth seed 0" in p.stdout
    assert "[rl-sweep] job 2/2 FAILED: random seed 0: srl-rl exited with 2: srl-rl: error: n_envs" in p.stdout
    rows = _csv(sweep / "rl-results.csv")
    assert [(r["column"], r["metric"]) for r in rows] == [("ground_truth", "success_rate"),
                                                          ("ground_truth", "mean_return"),
                                                          ("ground_truth", "wall_time_s")]  # its job row
    md = (sweep / "rl-results.md").read_text()
    assert "Missing or failed jobs" in md and "1_random_s0: srl-rl exited with 2" in md
    assert (sweep / "rl-learning_curves.png").stat().st_size > 10_000
    # the same command again keeps the ok job and reruns the failed one; another override is refused (one line)
    ok_json = (sweep / "0_ground_truth_s0" / "rl.json")
    stamp = (ok_json.stat().st_mtime_ns, ok_json.read_bytes())
    p = _sweep([str(definition), f"sweep_dir={sweep}", "eval.episodes=3"])
    lines = p.stderr.strip().splitlines()
    assert p.returncode == 2 and len(lines) == 1 and lines[0].startswith("sweeps.run: error: "), p.stderr
    assert "0_ground_truth_s0" in lines[0] and "eval.episodes=3" in lines[0] and "rerun=changed" in lines[0]
    p = _sweep([str(definition), f"sweep_dir={sweep}"])
    assert p.returncode == 1, p.stdout[-3000:] + p.stderr[-3000:]
    assert "[rl-sweep] job 1/2 already done: ground_truth seed 0" in p.stdout
    assert "[rl-sweep] job 2/2 restarted from step 0: random seed 0" in p.stdout
    assert (ok_json.stat().st_mtime_ns, ok_json.read_bytes()) == stamp
    # an expected job that left no rl.json at all is listed as missing by the collector
    (sweep / "0_ground_truth_s0" / "rl.json").unlink()
    c = subprocess.run([sys.executable, "-m", "sweeps.collect_rl", str(sweep)], cwd=ROOT, capture_output=True,
                       text=True)
    assert c.returncode == 1
    assert "ground_truth, seed 0: missing (no rl.json in" in (sweep / "rl-results.md").read_text()
    # another seed into a folder that has one: the summary counts this run's jobs, not every row of the folder
    other = tmp_path / "two_seeds"
    for seed in (0, 1):
        p = _sweep([str(definition), f"sweep_dir={other}", f"seeds={seed}", "columns=ground_truth"])
        assert p.returncode == 0, p.stdout[-3000:] + p.stderr[-3000:]
        assert "[rl-sweep] 1/1 jobs ok in " in p.stdout, p.stdout[-3000:]  # it said 2/1 on the second
    assert len({r["seed"] for r in _csv(other / "rl-results.csv")}) == 2
    # status lists the earlier seed's job too; a run of both seeds finds both done under their first folders
    st = subprocess.run([sys.executable, "-m", "sweeps.run", "status", f"sweep_dir={other}"], cwd=ROOT,
                        capture_output=True, text=True)
    assert "2 jobs: 2 done" in st.stdout, st.stdout + st.stderr
    folders = sorted(x.name for x in other.iterdir() if x.is_dir())
    p = _sweep([str(definition), f"sweep_dir={other}", "seeds=0,1", "columns=ground_truth"])
    assert p.returncode == 0, p.stdout[-3000:] + p.stderr[-3000:]
    assert "[rl-sweep] job 1/2 already done: ground_truth seed 0" in p.stdout, p.stdout[-3000:]
    assert "[rl-sweep] job 2/2 already done: ground_truth seed 1" in p.stdout and "2/2 jobs ok" in p.stdout
    assert sorted(x.name for x in other.iterdir() if x.is_dir()) == folders  # no job folder of a new index


def test_figure_prefers_the_evaluation_curve(tmp_path):
    from sweeps.rl_figures import curves, ok_jobs, sweep_figure

    for col, seed, succ in (("ground_truth", 0, 0.8), ("ground_truth", 1, 1.0), ("random", 0, 0.0)):
        d = tmp_path / f"{col}_{seed}"
        d.mkdir()
        curve = [{"steps": 100, "success_rate": succ / 2, "mean_return": 1.0},
                 {"steps": 200, "success_rate": succ, "mean_return": 2.0}]
        (d / "rl.json").write_text(json.dumps({"status": "ok", "column": col, "seed": seed, "success_rate": succ,
                                               "mean_return": 2.0, "curve": curve,
                                               "budget": {"steps_done": 200}}))
    data, source = curves(ok_jobs(tmp_path))
    assert source == "eval" and set(data["ground_truth"]) == {0, 1}
    assert data["random"][0][-1]["success_rate"] == 0.0
    out = sweep_figure(tmp_path, order=["random", "ground_truth"])
    assert out == tmp_path / "rl-learning_curves.png" and out.stat().st_size > 10_000
    (tmp_path / "random_0" / "rl.json").write_text(json.dumps({"status": "ok", "column": "random", "seed": 0,
                                                               "curve": [], "budget": {"steps_done": 200}}))
    data, source = curves(ok_jobs(tmp_path))  # a job without a curve: the rollouts' logs, none here
    assert source == "rollout" and data == {}


def test_job_folders_are_found_by_column_and_seed_whatever_their_record_holds(tmp_path):
    """``rl_job_dirs`` keys each ``<i>_<column>_s<seed>`` folder by its rl.json's column and seed; a record with a
    null seed, a list or broken JSON falls back to the folder's name; of two folders of one job the ok one wins."""
    from sweeps.folders import rl_job_dirs

    def job(name: str, record) -> Path:
        d = tmp_path / name
        d.mkdir()
        if record is not None:
            (d / "rl.json").write_text(record if isinstance(record, str) else json.dumps(record))
        return d

    a = job("0_pixels_s2", {"status": "ok", "column": "pixels", "seed": None})
    b = job("1_random_s3", [1, 2])
    c = job("2_vae_s0", "{not json")
    d = job("3_inverse_s1", None)
    e = job("7_inverse_s1", {"status": "failed", "column": "inverse", "seed": 1})
    f = job("0_priors5_s4", {"status": "ok", "column": "priors5", "seed": 5})  # the record's seed wins
    job("notes_s1", None)  # not a job folder: no index
    os.utime(d, (1_000, 1_000))
    os.utime(e, (2_000, 2_000))  # neither ok: the newer wins
    assert rl_job_dirs(tmp_path) == {("pixels", 2): a, ("random", 3): b, ("vae", 0): c, ("priors5", 5): f,
                                     ("inverse", 1): e}
    (d / "rl.json").write_text(json.dumps({"status": "ok", "column": "inverse", "seed": 1}))
    os.utime(d, (1_000, 1_000))  # the older folder wins when its record is ok
    assert rl_job_dirs(tmp_path)[("inverse", 1)] == d


@pytest.mark.slow
def test_smoke_rl_sweep_end_to_end_then_reuse(data_root, tiny_button_dir, tmp_path):
    sweep = tmp_path / "sweep"
    p = _sweep(["rl_smoke", f"data_root={data_root}", f"sweep_dir={sweep}"])
    assert p.returncode == 0, p.stdout[-4000:] + p.stderr[-4000:]
    out = p.stdout
    assert "[rl-sweep] stage 1: training the representations" in out and "[sweep] 1/1 finished" in out
    assert out.index("[rl-sweep] stage 2: 3 srl-rl jobs") < out.index("[rl-sweep] job 3/3 ok: random seed 0")
    rows = _csv(sweep / "rl-results.csv")
    assert [(r["column"], r["seed"], r["split"], r["metric"]) for r in rows] == [
        (c, "0", *sm) for c in ("ground_truth", "priors5", "random")
        for sm in (("eval", "success_rate"), ("eval", "mean_return"), ("job", "wall_time_s"))]
    assert all(float(r["value"]) > 0 for r in rows if r["metric"] == "wall_time_s")
    rows = [r for r in rows if r["split"] == "eval"]
    for r in rows:
        v = float(r["value"])
        assert (0 <= v <= 1) if r["metric"] == "success_rate" else (-8 <= v <= 8)  # 8-step episodes
    assert (sweep / "rl-learning_curves.png").stat().st_size > 10_000
    priors = json.loads((sweep / "1_priors5_s0" / "rl.json").read_text())
    assert priors["obs"]["run"]["method"] == "priors" and priors["budget"]["steps_done"] == 256
    assert Path(priors["env"]["run"]).parent == sweep / "representations"
    m = json.loads((sweep / "sweep.json").read_text())
    assert m["representations"]["returncode"] == 0 and "finished" in m

    again = _sweep(["rl_smoke", f"data_root={data_root}", f"sweep_dir={sweep}"])  # resumes: nothing to redo
    assert again.returncode == 0 and again.stdout.count("already done") == 3
    assert "every needed run is already in" in again.stdout

    reused = tmp_path / "reused"
    p = _sweep(["rl_smoke", "columns=priors5", f"reuse={sweep / 'representations'}", f"sweep_dir={reused}"])
    assert p.returncode == 0, p.stdout[-4000:] + p.stderr[-4000:]
    assert "reused from" in p.stdout and not (reused / "representations").exists()
    rl = json.loads((reused / "0_priors5_s0" / "rl.json").read_text())
    assert rl["env"]["run"] == priors["env"]["run"]
    assert rl["success_rate"] == priors["success_rate"] and rl["mean_return"] == priors["mean_return"]  # seeded


def test_the_sweep_side_imports_no_torch():
    code = ("import sys, sweeps.run, sweeps.rl_run, sweeps.rl_figures, sweeps.collect_rl; "
            "heavy = {'torch', 'lightning', 'stable_baselines3'} & set(sys.modules); assert not heavy, heavy")
    p = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True)
    assert p.returncode == 0, p.stderr


def _procs() -> dict[int, tuple[int, int, int]]:
    """{pid: (ppid, process group, session)} of every live process (from /proc; zombies left out)."""
    out = {}
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if fields[0] not in ("Z", "X"):
            out[int(stat.parent.name)] = (int(fields[1]), int(fields[2]), int(fields[3]))
    return out


def _tree(root: int) -> set[int]:
    procs, out, todo = _procs(), set(), [root]
    while todo:
        parent = todo.pop()
        for pid, (ppid, _, _) in procs.items():
            if ppid == parent and pid not in out:
                out.add(pid)
                todo.append(pid)
    return out


def _sessions(pids: set[int]) -> set[int]:
    procs = _procs()
    return {procs[p][2] for p in pids if p in procs}


def _sighup_default() -> None:
    """In the child before exec: SIGHUP at its default (``nohup make test`` leaves it ignored, and an ignored signal
    stays ignored across exec: the sweep would then, rightly, not stop on it)."""
    signal.signal(signal.SIGHUP, signal.SIG_DFL)


def _stop_rl_sweep(args: list[str], sweep: Path, log: Path, ready, again: bool = False, sig: int = signal.SIGTERM,
                   reader_gone: bool = False) -> tuple[set[int], list[int]]:
    """Start ``sweeps.run <args>`` in its own session, wait until ``ready(sweep)``, send it ``sig`` (``again``: a
    second SIGTERM once it says it is stopping; ``reader_gone``: its output is a pipe, closed before the signal, as
    ``| head`` would); check it exits with 128 + the signal and that 3 s later nothing is left of the tree seen
    before the signal, of the sessions of that tree (the sweep's own, each srl-rl job's, stage 1's multirun) or of
    any live ``job.pid``. Returns (tree, job.pid pids)."""
    env = dict(os.environ, OMP_NUM_THREADS="1", WANDB_MODE="offline", PYTHONWARNINGS="ignore")
    out = subprocess.PIPE if reader_gone else open(log, "w")  # noqa: SIM115
    proc = subprocess.Popen([sys.executable, "-m", "sweeps.run", *args], cwd=ROOT, env=env, stdout=out,
                            stderr=subprocess.STDOUT, start_new_session=True,
                            preexec_fn=_sighup_default)  # as from a terminal, even when the tests run under nohup
    t0 = time.time()
    while not ready(sweep):
        assert proc.poll() is None and time.time() - t0 < 300, "" if reader_gone else log.read_text()[-3000:]
        time.sleep(0.1)
    pids = [json.loads(f.read_text())["pid"] for f in sweep.glob("**/job.pid")]
    tree = _tree(proc.pid)
    sessions = _sessions(tree) | {proc.pid}
    assert set(pids) <= tree, (pids, tree)
    if reader_gone:
        proc.stdout.close()
    os.kill(proc.pid, sig)
    if again:  # a second SIGTERM while the jobs stop (a supervisor's, a second Ctrl-C): the stop goes on to its end
        while "stopping every job" not in log.read_text() and proc.poll() is None:
            time.sleep(0.02)
        os.kill(proc.pid, signal.SIGTERM)
    assert proc.wait(timeout=60) == 128 + sig, "" if reader_gone else log.read_text()[-3000:]
    time.sleep(3)
    left = {p: v for p, v in _procs().items() if p in tree or p in pids or v[2] in sessions}
    assert not left, f"processes of the sweep alive 3 s after it exited: {left}"
    name = signal.Signals(sig).name
    assert json.loads((sweep / "sweep.json").read_text())["stopped"] == name
    if not reader_gone:
        text = log.read_text()
        assert f"[rl-sweep] {name}: stopping every job" in text, text[-3000:]
        assert f"[rl-sweep] stopped by {name}" in text, text[-3000:]
    return tree, pids


def _two_jobs(tmp_path: Path) -> Path:
    definition = tmp_path / "long_rl.yaml"
    definition.write_text(yaml.safe_dump({
        "name": "long_rl", "kind": "rl", "env": "static_button_distractors", "total_steps": 10**6, "seeds": [0],
        "columns": [{"column": "ground_truth", "obs": "ground_truth"}, {"column": "random", "obs": "random"}],
        "overrides": TINY}))
    return definition


@pytest.mark.parametrize("moment", ["starting", pytest.param("training", marks=pytest.mark.slow)])
def test_sigterm_ends_every_process_of_an_rl_sweep(moment, tmp_path):
    """SIGTERM while its two srl-rl jobs (each in its own session) start (``starting``: their job.pid written, the
    interpreters importing) or train (``training``: PPO's first rollouts logged, the SubprocVecEnv workers up;
    about a minute on 2 cores, slow; a second SIGTERM while they stop, as a benchmark forwarding a second one gave
    once: it had cut the stop short): every process of the sweep is gone 3 s after it exits, and each job's folder
    records the interruption."""
    sweep = tmp_path / "sweep"
    jobs = [sweep / "0_ground_truth_s0", sweep / "1_random_s0"]
    if moment == "starting":
        def ready(_):
            return all((d / "job.pid").is_file() for d in jobs)
    else:
        def ready(_):
            return all((d / "logs" / "progress.csv").is_file() and (d / "job.pid").is_file() for d in jobs)
    tree, pids = _stop_rl_sweep([str(_two_jobs(tmp_path)), "jobs=2", f"sweep_dir={sweep}"], sweep,
                                tmp_path / "sweep.log", ready, again=moment == "training")
    assert len(pids) == 2
    if moment == "training":
        assert len(tree) > 2 + 2 * 2  # the jobs, their env workers (and multiprocessing's helpers)
    for d in jobs:
        rl = json.loads((d / "rl.json").read_text())
        assert rl["status"] == "interrupted" and "restarts from step 0" in rl["error"], rl
        assert not (d / "job.pid").exists()


@pytest.mark.parametrize("how", ["reader gone, then SIGTERM", "SIGHUP"])
def test_a_closed_terminal_or_a_gone_reader_still_ends_every_process(how, tmp_path):
    """Two ways an RL sweep once left its jobs running with no sweep (``sweeps.stopping``): its output's reader gone
    (``| head``; the stop's first line raised BrokenPipeError) and SIGHUP (a closed terminal: Python's default ended
    the sweep at once). Now each stops the jobs (starting, as above) and records them: exit 128 + the signal."""
    sweep = tmp_path / "sweep"
    jobs = [sweep / "0_ground_truth_s0", sweep / "1_random_s0"]

    def ready(_):
        return all((d / "job.pid").is_file() for d in jobs)

    sig = signal.SIGHUP if how == "SIGHUP" else signal.SIGTERM
    _, pids = _stop_rl_sweep([str(_two_jobs(tmp_path)), "jobs=2", f"sweep_dir={sweep}"], sweep, tmp_path / "sweep.log",
                             ready, sig=sig, reader_gone=how != "SIGHUP")
    assert len(pids) == 2
    for d in jobs:
        assert json.loads((d / "rl.json").read_text())["status"] == "interrupted"
        assert not (d / "job.pid").exists()


@pytest.mark.slow  # tens of seconds on 2 cores: keeps the default suite under ~10 min (`make test-slow` runs it)
def test_sigterm_during_stage_1_ends_the_representations_sweep_too(data_root, tiny_button_dir, tmp_path):
    """SIGTERM while stage 1 (``sweeps.run smoke`` into ``<sweep>/representations``, its own session, whose
    multirun and jobs have sessions of their own) trains: the same, down to stage 1's jobs, which record
    themselves as interrupted; no srl-rl job was started. (About 20 s on 2 cores.)"""
    definition = tmp_path / "learned_rl.yaml"
    definition.write_text(yaml.safe_dump({
        "name": "learned_rl", "kind": "rl", "env": "static_button_distractors", "total_steps": 256, "seeds": [0],
        "representations": {"sweep": "smoke", "overrides": ["epochs=50"]},  # stage 1 trains long enough to stop
        "columns": [{"column": "priors5", "obs": "learned", "train": "priors5_freeze3"}], "overrides": TINY}))
    sweep = tmp_path / "sweep"

    def ready(_):
        return any((d / "job.pid").is_file() and (d / "checkpoints" / "last.ckpt").is_file()
                   for d in (sweep / "representations").glob("*_s0"))

    _stop_rl_sweep([str(definition), f"data_root={data_root}", f"sweep_dir={sweep}"], sweep, tmp_path / "sweep.log",
                   ready)
    states = {d.name: json.loads((d / "metrics.json").read_text())["status"]
              for d in (sweep / "representations").glob("*_s0") if (d / "metrics.json").is_file()}
    assert "interrupted" in states.values(), states
    assert not list(sweep.glob("*_s0/rl.json"))
