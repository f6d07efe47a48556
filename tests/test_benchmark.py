"""``python -m sweeps.run benchmark``: the plan and its estimate (dry run, the whole CPU benchmark and one new column),
the documented times are their pages', the floor check, and (slow) a toy method registered through the registry alone
run on the four tiny tables, ending with its row in a regenerated leaderboard."""

from __future__ import annotations

import hashlib
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from srl.machine import describe, machine
from sweeps.benchmark import estimate_lines, floor_check, load_benchmark, plan

ROOT = Path(__file__).resolve().parent.parent
FIXTURE = ROOT / "tests" / "fixtures" / "benchmark"
TOY = "toy_bench_colour"


def _run(*args, env=None, timeout=300):
    return subprocess.run([sys.executable, "-m", "sweeps.run", *args], cwd=ROOT, capture_output=True, text=True,
                          timeout=timeout, env=env)


def test_documented_times_are_written_in_their_pages():
    doc = yaml.safe_load((ROOT / "sweeps" / "benchmark_times.yaml").read_text())
    entries = [e for key in ("tables", "columns", "rl") for e in doc[key]]
    assert entries
    for e in entries:
        assert e["text"] in (ROOT / e["page"]).read_text(), (e["page"], e["text"])
    machines = {m["page"]: m for m in doc["machines"]}  # every cited page says where it measured, or is "not recorded"
    assert {e["page"] for e in entries} <= set(machines)
    for m in machines.values():
        assert m.get("text", "") in (ROOT / m["page"]).read_text() and ("text" in m) != ("not recorded" in m["said"])


def test_dry_run_of_the_whole_cpu_benchmark_plans_every_part_and_prints_the_estimate(tmp_path):
    out = _run("benchmark", "columns=all", "profile=cpu", "rl=true", f"sweep_dir={tmp_path / 'b'}", "dry_run=true",
               timeout=60)
    assert out.returncode == 0, out.stderr
    lines = out.stdout.splitlines()
    for part in ("table1", "table2", "table3", "table4", "rl"):
        assert any(x.startswith(f"[benchmark] estimate {part}: ") for x in lines), part
    on = next(x for x in lines if x.startswith("[benchmark] the documented times were measured on "))
    assert "AMX-BF16" in on and f"this machine: {describe(machine())} " in on  # where the times come from, and here
    total = next(x for x in lines if x.startswith("[benchmark] estimate: "))
    assert total.startswith("[benchmark] estimate: about ") and " h in all" in total
    hours = float(total.split("about ")[1].split(" h")[0])
    assert 12 < hours < 16  # by the committed times: ~12.7 h, + ~1.4 h for the 60 _srlzoo jobs (issue 38)
    # a table sweep's own columns take its documented mean job, not the mean of the table's other (measured) columns
    t2 = next(x for x in lines if x.startswith("[benchmark] estimate table2: "))
    assert "documented: ground_truth 50 s" in t2 and "the table's mean job" not in t2
    planned = plan(load_benchmark(ROOT / "sweeps" / "benchmark.yaml"), {"columns": "all", "rl": "true"}, [],
                   tmp_path / "b")
    assert hours == pytest.approx(sum(p["estimate_s"] for p in planned["parts"]) / 3600, abs=0.06)
    # every committed column of table 1 under cpu, the anchors' included, and no column the committed cpu rows lack
    t1 = next(x for x in lines if x.startswith("[benchmark] table1: "))
    assert "split_ae_inverse_reward" in t1 and "priors5_ref_random" in t1 and "pretrained_pca" not in t1
    rl = next(x for x in lines if x.startswith("[benchmark] rl: "))
    assert f"reuse={tmp_path / 'b' / 'table2'}" in rl and "priors5_inverse" in rl
    assert not (tmp_path / "b").exists()  # a dry run writes nothing


def test_dry_run_of_one_column_adds_the_floor_and_estimates_from_the_wall_time_rows(tmp_path):
    results = tmp_path / "results"
    results.mkdir()
    (results / "table1-cpu.csv").write_text(
        "column,seed,split,metric,value\nground_truth,0,val,knn_mse,0.1\nground_truth,0,job,wall_time_s,10\n"
        "pixels,0,val,knn_mse,0.2\npixels,0,job,wall_time_s,30\n")
    out = _run("benchmark", "columns=pca", "rl=true", f"results={results}", "seeds=0,1", "dry_run=true", timeout=60)
    assert out.returncode == 0, out.stderr
    lines = out.stdout.splitlines()
    t1 = next(x for x in lines if x.startswith("[benchmark] estimate table1: "))
    # ground_truth's own rows (10 s), pca (no time of its own) at the table's mean job (20 s):
    # (2 x 10 + 2 x 20) / 2 jobs at a time
    assert t1.startswith("[benchmark] estimate table1: 30 s for 4 job(s) to go") and "wall_time_s rows" in t1
    t2 = next(x for x in lines if x.startswith("[benchmark] estimate table2: "))
    assert "unknown" in t2  # no file and no documented time there
    assert any(x.startswith("[benchmark] table3: ground_truth, pca x seeds 0,1") for x in lines)
    assert any(x.startswith("[benchmark] rl: pca x seeds 0,1") for x in lines)


def test_parts_runs_a_piece_and_names_the_others():
    out = _run("benchmark", "columns=pca", "rl=true", "parts=table1,rl", "seeds=0", "dry_run=true", timeout=60)
    assert out.returncode == 0, out.stderr
    lines = out.stdout.splitlines()
    assert any(x.startswith("[benchmark] table1: ground_truth, pca x seeds 0: python -m sweeps.run") for x in lines)
    assert any(x.startswith("[benchmark] rl: pca x seeds 0: python -m sweeps.run") for x in lines)
    assert "[benchmark] table2: not in parts=table1,rl" in lines
    assert "[benchmark] table4: not in parts=table1,rl" in lines
    assert any(x.startswith("[benchmark] estimate table3: ") and x.endswith("; not in this run")
               for x in lines)  # the estimate is the whole benchmark's, and says which parts this run leaves
    assert any(x.startswith("[benchmark] estimate: ") and "for this run" in x and x.endswith("(parts=table1,rl)")
               for x in lines), lines
    # table 2 does not run first and the bare folder lacks pca's seed-0 run: the RL part trains it first
    enc = next(x for x in lines if x.startswith("[benchmark] rl: first its encoders: python -m sweeps.run "))
    assert enc.endswith("table2.yaml sweep_dir=" + enc.split("sweep_dir=")[1].split()[0] + " seeds=0 columns=pca") \
        and "/table2 " in enc, enc
    assert any(x.startswith("[benchmark] estimate rl's encoders: ") and "for 1 table2 job(s) first (pca x seeds 0"
               in x for x in lines), lines
    whole = _run("benchmark", "columns=pca", "rl=true", "seeds=0", "dry_run=true", timeout=60).stdout
    assert "first its encoders" not in whole and "rl's encoders" not in whole  # the table-2 part runs before it
    bad = _run("benchmark", "columns=pca", "parts=table9", "dry_run=true", timeout=60)
    assert bad.returncode == 2 and "parts=table9: table9 not among this benchmark's parts" in bad.stderr
    assert len(bad.stderr.strip().splitlines()) == 1


def test_the_estimate_of_a_run_of_some_parts_counts_only_those_parts():
    def part(name, seconds, left, unknown=0, encoders=None):
        return {"name": name, "estimate_s": seconds, "jobs_left": left, "unknown_jobs": unknown, "how": "documented",
                "encoders": encoders, "source": "table2"}

    enc = {"estimate_s": 60.0, "jobs_left": 1, "unknown_jobs": 0, "columns": ["a"], "seeds": [0]}
    p = {"jobs": 2, "parts": [part("table1", 60.0, 2), part("table2", 600.0, 4), part("rl", 120.0, 3, 1, enc)]}
    lines = estimate_lines(p, ["rl"])
    # the whole benchmark's jobs to go: 60 + 600 + 120 + 60 s = 14 min; this run: rl's 120 s and its encoders' 60 s
    assert "[benchmark] estimate: about 14 min in all, not counting 1 job(s) of unknown time, 2 jobs at a time" \
        in "\n".join(lines)
    assert "[benchmark] estimate: about 3 min for this run, not counting 1 job(s) of unknown time (parts=rl)" \
        in lines, lines
    assert [x.endswith("; not in this run") for x in lines if x.startswith("[benchmark] estimate table")] == \
        [True, True]
    assert not any(x.endswith("; not in this run") for x in lines if x.startswith("[benchmark] estimate rl"))
    whole = estimate_lines(p)  # every part runs: no line for "this run", no part marked
    assert not any("for this run" in x or "not in this run" in x for x in whole)
    assert whole[-1].startswith("[benchmark] estimate: about 14 min in all")


def test_unknown_column_is_one_line():
    out = _run("benchmark", "columns=no_such_column", "dry_run=true", timeout=60)
    assert out.returncode == 2 and out.stderr.strip().count("\n") == 0 and "no_such_column" in out.stderr


def test_floor_check():
    def rows(value, seeds=(0, 1)):
        return [{"column": "gt", "seed": s, "split": sp, "metric": "knn_mse", "value": value}
                for s in seeds for sp in ("val", "train")]

    assert floor_check(rows(0.5), rows(0.5), "gt", [0, 1])[0]
    same, why = floor_check(rows(0.6), rows(0.5), "gt", [0, 1])
    assert not same and "differs" in why
    assert not floor_check(rows(0.5), [], "gt", [0, 1])[0]


def _digest(folder: Path) -> str:
    h = hashlib.sha256()
    for p in sorted(folder.iterdir()):
        if p.is_file():
            h.update(p.name.encode() + p.read_bytes())
    return h.hexdigest()


@pytest.mark.slow
def test_toy_method_on_the_tiny_tables_ends_on_a_regenerated_leaderboard(tmp_path, data_root):
    # the toy method is registered through the registry alone (plugin/toy_bench_method.py), in each subprocess of the
    # benchmark (plugin/sitecustomize.py); its column's yaml is kept outside conf/ (hydra.searchpath)
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(FIXTURE / "plugin"), os.environ.get("PYTHONPATH", "")]),
               OMP_NUM_THREADS="1")
    committed = _digest(ROOT / "docs" / "results")
    b = tmp_path / "b"
    out = _run(str(FIXTURE / "benchmark.yaml"), f"columns={TOY}", f"sweep_dir={b}", f"data_root={data_root}",
               "launcher=basic", f"hydra.searchpath=[file://{FIXTURE / 'conf'}]", "callbacks.viewer=false", env=env)
    assert out.returncode == 0, out.stdout[-3000:] + out.stderr[-3000:]
    assert "[benchmark] estimate: " in out.stdout
    for n in (1, 2, 3, 4):
        assert (b / f"table{n}-cpu-{TOY}.csv").is_file()
    assert "[benchmark] does the rerun give the committed numbers: " in out.stdout
    page = (b / "reproduce.md").read_text()
    assert f"| `{TOY}` | " in page  # the toy: not committed
    assert f"Rerun on: {describe(machine())}." in page  # the run that wrote the page, before its piece is recorded
    board = (b / "leaderboard" / "leaderboard.md").read_text()
    row = next(x for x in board.splitlines() if f"`{TOY}`" in x)
    assert "new, other data" in row and row.count("(1)") == 4  # one seed on each of the four cpu tables
    assert "## New rows" in board and "tiny_colorful" in board
    marks = json.loads((b / "leaderboard" / "new-rows.json").read_text())
    assert marks["columns"][TOY]["marks"] == ["new", "other data"]  # the tiny data's floor is not the committed one
    regen = subprocess.run([sys.executable, "-m", "sweeps.leaderboard", str(b / "leaderboard"), "--check"], cwd=ROOT,
                           capture_output=True, text=True, timeout=120)
    assert regen.returncode == 0, regen.stderr
    status = _run("status", f"sweep_dir={b}", timeout=60)
    assert status.returncode == 0 and "[status] part table4:" in status.stdout
    assert "[status] benchmark: about 0 s left" in status.stdout
    assert _digest(ROOT / "docs" / "results") == committed  # the committed results are not touched


@pytest.mark.slow
def test_rl_true_and_publish_put_a_column_on_a_copy_of_the_committed_results(tmp_path, data_root):
    """``rl=true publish=true`` with a registered column (``untrained``) on the tiny tables and the tiny RL table: the
    RL part's encoders are the table-2 part's runs, the new CSVs land in the results folder (a copy of docs/results
    here) whose pages are regenerated with the new row and its RL cell; the same command again resumes with nothing
    to run and refuses to publish over the files it wrote."""
    import shutil

    results = tmp_path / "results"
    shutil.copytree(ROOT / "docs" / "results", results)
    committed = _digest(ROOT / "docs" / "results")
    b = tmp_path / "b"
    args = [str(FIXTURE / "benchmark.yaml"), "columns=untrained", "rl=true", "publish=true", f"results={results}",
            f"sweep_dir={b}", f"data_root={data_root}", "launcher=basic", "callbacks.viewer=false"]
    env = dict(os.environ, OMP_NUM_THREADS="1")
    out = _run(*args, env=env, timeout=600)
    assert out.returncode == 0, out.stdout[-3000:] + out.stderr[-3000:]
    assert "[benchmark] rl: untrained" in out.stdout
    rl = json.loads(next((b / "rl").glob("*_untrained_s0/rl.json")).read_text())
    assert rl["status"] == "ok" and rl["obs"]["name"] == "learned" and rl["obs"]["run"]["method"] == "untrained"
    runs = json.loads((b / "rl" / "sweep.json").read_text())["representations"]["runs"]
    assert Path(runs["untrained_s0"]).parent == b / "table2"  # the table-2 part's run is the encoder
    for name in [f"table{n}-cpu-untrained.csv" for n in (1, 2, 3, 4)] + ["rl-table2-untrained.csv"]:
        assert (results / name).is_file() and (b / name).is_file(), name
    board = (results / "leaderboard.md").read_text()
    row = next(x for x in board.splitlines() if "| `untrained` |" in x)
    assert row.count("(1)") == 5 and "new, other data" in row, row  # four tables and the RL table, one seed each
    regen = subprocess.run([sys.executable, "-m", "sweeps.leaderboard", str(results), "--check"], cwd=ROOT,
                           capture_output=True, text=True, timeout=120)
    assert regen.returncode == 0, regen.stdout + regen.stderr
    again = _run(*args, env=env, timeout=300)
    assert again.returncode == 2 and "publish=true" in again.stderr and "exists already" in again.stderr, again.stderr
    assert len(again.stderr.strip().splitlines()) == 1
    assert "[benchmark] estimate rl: 0 s for 0 job(s) to go" in again.stdout, again.stdout  # resumed: all done
    assert "job 1/1 already done: untrained seed 0" in again.stdout
    pieces = json.loads((b / "benchmark.json").read_text())["pieces"]  # each run of the command: the measured time
    assert [x["parts"] for x in pieces] == [["table1", "table2", "table3", "table4", "rl"]] * 2
    assert pieces[0]["rc"] == 0 and pieces[0]["wall_s"] > pieces[1]["wall_s"] > 0
    status = _run("status", f"sweep_dir={b}", timeout=60)
    assert "[status] benchmark measured so far: " in status.stdout and "over 2 run(s) of the command" in status.stdout
    assert _digest(ROOT / "docs" / "results") == committed


@pytest.mark.slow
def test_the_rl_part_alone_on_a_bare_folder_trains_its_encoders_first(tmp_path, data_root):
    """``parts=rl`` on a new machine (a bare sweep folder): the RL part trains its encoders with the table-2 part's
    sweep into its folder, then runs; the same command again has nothing to train."""
    b = tmp_path / "b"
    args = [str(FIXTURE / "benchmark.yaml"), "columns=untrained", "rl=true", "parts=rl", f"sweep_dir={b}",
            f"data_root={data_root}", "launcher=basic", "callbacks.viewer=false"]
    env = dict(os.environ, OMP_NUM_THREADS="1")
    out = _run(*args, env=env, timeout=600)
    assert out.returncode == 0, out.stdout[-3000:] + out.stderr[-3000:]
    assert "[benchmark] rl: " + str(b / "table2") + " lacks 1 of its encoders (untrained x seeds 0)" in out.stdout
    assert json.loads(next((b / "table2").glob("*_untrained_s0/metrics.json")).read_text())["status"] == "ok"
    rl = json.loads(next((b / "rl").glob("*_untrained_s0/rl.json")).read_text())
    assert rl["status"] == "ok" and rl["obs"]["run"]["method"] == "untrained"
    assert not list(b.glob("table1*")) and not (b / "table3").exists()  # only the encoders' table ran
    pieces = json.loads((b / "benchmark.json").read_text())["pieces"]
    assert [x["parts"] for x in pieces] == [["rl"]] and pieces[0]["rc"] == 0
    again = _run(*args, env=env, timeout=300)
    assert again.returncode == 0 and "lacks" not in again.stdout and "rl's encoders" not in again.stdout, again.stdout


def test_job_costs_name_the_costliest_columns_with_their_shares():
    from sweeps.status import costs_line, costs_text, job_costs

    rows = [{"column": c, "state": st, "wall_time_s": t} for c, st, t in [
        ("ae", "done", 300.0), ("ae", "done", 300.0), ("vae", "done", 200.0), ("gt", "done", 50.0),
        ("pca", "done", 30.0), ("pca", "done", 20.0), ("pca", "running", None), ("gt", "failed", None)]]
    total, n, items = job_costs(rows)
    assert (total, n) == (900.0, 6)  # only the done jobs count
    assert items == [("ae", 2, 600.0), ("vae", 1, 200.0), ("gt", 1, 50.0), ("pca", 2, 50.0)]  # ties by name
    assert costs_text(items, total, top=2) == ("ae 600 s over 2 jobs (67 %), vae 200 s over 1 job (22 %), "
                                               "the other 2 columns 100 s (11 %)")
    assert costs_line(rows).startswith("[status] job time: 900 s over 6 done jobs; costliest: ae 600 s")
    assert costs_line([{"column": "ae", "state": "running", "wall_time_s": None}]) is None


def _job(folder: Path, n: int, column: str, seed: int, state: str, seconds: float) -> None:
    from sweeps.folders import write_pid_file

    d = folder / f"{n}_{column}_s{seed}"
    (d / ".hydra").mkdir(parents=True)
    (d / ".hydra" / "overrides.yaml").write_text(yaml.safe_dump([f"experiment=cols/{column}", f"seed={seed}"]))
    if state == "done":
        (d / "metrics.json").write_text(json.dumps({"status": "ok", "wall_time_s": seconds}))
    else:  # running for ``seconds``: a pid file of this test's own process (alive)
        import time

        info = json.loads(write_pid_file(d).read_text())
        (d / "job.pid").write_text(json.dumps({**info, "started": time.time() - seconds}))


def test_status_of_a_started_part_prices_its_columns_by_the_plan_not_by_the_first_done_ones(tmp_path):
    """Table 2 just started: the ground truth done at 3 s a job, an autoencoder running for 100 s, planned at 400 s a
    job. The part's time left is each job at its column's done mean, else at the plan's time (not 3 s for every
    job, as a lone sweep's estimate would say); the job time names the costliest columns, over the parts."""
    from sweeps.benchmark import part_left, status_lines

    root = tmp_path / "b"
    t1, t2 = root / "table1", root / "table2"
    jobs = {t1: [("gt", 0, "done", 5.0), ("ae", 0, "done", 360.0)],
            t2: [("gt", 0, "done", 3.0), ("gt", 1, "done", 3.0), ("ae", 0, "running", 100.0)]}
    expected = {t1: [("gt", 0), ("ae", 0)], t2: [(c, s) for c in ("gt", "ae", "vae") for s in (0, 1)]}
    for folder, js in jobs.items():
        folder.mkdir(parents=True)
        (folder / "sweep.json").write_text(json.dumps({
            "name": folder.name, "dataset": "d", "profile": "cpu", "jobs": 2,
            "expected": [{"column": c, "seed": s} for c, s in expected[folder]]}))
        for n, j in enumerate(js):
            _job(folder, n, *j)
    plan_s = {"gt": 50.0, "ae": 400.0, "vae": 600.0}
    (root / "benchmark.json").write_text(json.dumps({"name": "b", "columns": "all", "profile": "cpu", "parts": [
        {"name": "table1", "dir": str(t1), "estimate_s": 0.0, "job_s": plan_s},
        {"name": "table2", "dir": str(t2), "estimate_s": 1000.0, "job_s": plan_s},
        {"name": "table3", "dir": str(root / "table3"), "estimate_s": 7200.0}]}))
    # to go in table 2: ae s0 (400 - 100 s), ae s1 (400), vae s0 and s1 (600 each), 2 at a time: 950 s
    from sweeps.status import sweep_jobs

    left, partial = part_left(sweep_jobs(t2)[1], plan_s, 2)
    assert left == pytest.approx(950.0, abs=2.0) and not partial
    assert part_left(sweep_jobs(t2)[1], {"gt": 50.0, "ae": 400.0}, 2)[1]  # vae with no time: partial
    lines = status_lines(root)
    assert "  [status] nothing left" in lines  # table 1
    ae = next(x for x in lines if x.lstrip().startswith("ae seed 0") and "running" in x)
    assert "about 5 min left" in ae, ae  # the plan's 400 s less the 100 s it has run, not "time left unknown"
    assert any(x.startswith("  [status] about 16 min left (each job to go at its column's done jobs' mean") for x in
               lines), lines
    assert lines[-2].startswith("[status] benchmark: about 2.3 h left")  # 950 s + table 3's 7 200 s
    assert lines[-1] == ("[status] benchmark job time so far: 371 s over 4 done jobs in 2 part(s); costliest: table1 "
                         "ae 360 s over 1 job (97 %), table2 gt 6 s over 2 jobs (2 %), table1 gt 5 s over 1 job "
                         "(1 %)"), lines[-1]


def test_verdict_of_a_rerun_against_the_committed_seeds():
    from sweeps.reproduce import verdict

    committed = {0: 1.0, 1: 2.0, 2: 3.0}  # mean 2, sample std 1
    assert verdict(dict(committed), committed) == ("identical", True)
    assert verdict({0: 1.0, 1: 2.0, 2: 3.0 + 1e-9}, committed) == ("identical", True)  # relative 3e-10
    assert verdict({0: 2.0, 1: 3.0, 2: 4.0}, committed) == ("within the committed spread", True)  # gap 1 = 1 std
    text, ok = verdict({0: 4.0, 1: 5.0, 2: 6.0}, committed)  # gap 3
    assert not ok and "outside" in text and "(3.0 committed std)" in text
    assert verdict({0: 1.0, 1: 2.0}, committed) == ("within the committed spread", True)  # fewer seeds: not identical
    assert verdict({0: 0.0, 1: 0.65, 2: 0.0}, {0: 0.0, 1: 0.0, 2: 0.0}) == (  # no committed spread: the gap
        "**outside** the committed spread (every committed seed 0; the means 0.217 apart)", False)
    assert verdict({0: 1.0, 1: 1.0}, {0: 1.0, 1: 1.0, 2: 1.0}) == ("within the committed spread", True)
    assert verdict({0: 5.0}, {0: 1.0}) == ("no committed spread (one seed)", None)
    assert verdict({0: 1.0}, {}) == ("not committed", None)
    assert verdict({}, committed) == ("not run here", None)
    assert verdict({0: float("nan"), 1: 2.0, 2: 3.0}, {0: float("nan"), 1: 2.0, 2: 3.0}) == ("identical", True)


def test_reproduce_page_of_a_benchmark_folder(tmp_path):
    """A part with results beside the committed CSVs: one row per column it ran, its verdict, and the count line;
    a part with no results says so; the command writes the page and a folder that is no benchmark is one line."""
    from sweeps.reproduce import main, report

    results, root = tmp_path / "results", tmp_path / "b"
    results.mkdir()
    (root / "table1").mkdir(parents=True)

    def csv(path, rows):
        path.write_text("column,seed,split,metric,value\n" + "".join(
            f"{c},{s},val,knn_mse_ratio,{v!r}\n" for c, s, v in rows))

    csv(results / "table1-cpu.csv", [("gt", s, 1.0) for s in range(3)] + [("ae", s, 10.0 + s) for s in range(3)])
    csv(results / "table1-cpu-anchors.csv", [("vae", s, 50.0 + s) for s in range(3)])
    csv(root / "table1" / "results.csv", [("gt", s, 1.0) for s in range(3)] + [("ae", s, 11.0 + s) for s in range(3)]
        + [("vae", s, 60.0 + s) for s in range(3)] + [("toy", s, 2.0) for s in range(3)])
    with open(root / "table1" / "results.csv", "a") as f:  # the jobs' wall times: ae 300 s a job, vae 100 s
        f.write("".join(f"{c},{s},job,wall_time_s,{t}\n" for c, t in (("ae", 300.0), ("vae", 100.0)) for s in range(3)))
    manifest = {"profile": "cpu", "results": str(results), "parts": [
        {"name": "table1", "kind": "table", "table": 1, "dir": str(root / "table1"), "floor": "gt",
         "new": ["gt", "ae", "vae", "toy"]},
        {"name": "table2", "kind": "table", "table": 2, "dir": str(root / "table2"), "floor": "gt", "new": ["gt"]}],
        "pieces": [{"wall_s": 9.0, "parts": ["table1"], "host": "vm"}, {"wall_s": 9.0, "parts": ["table1"], "machine":
                                                                         {"cpu": "AMD EPYC", "cores": 2,
                                                                          "bf16_native": False}}]}
    (root / "benchmark.json").write_text(json.dumps(manifest))
    for name, config in [("0_gt_s0", {"evaluated": "none", "precision": None}), ("1_ae_s0", {"precision": "32-true"}),
                         ("2_ae_s1", {"precision": "32-true"}), ("3_ae_s2", {})]:  # the last: before precision was kept
        (root / "table1" / name).mkdir()
        (root / "table1" / name / "metrics.json").write_text(json.dumps({"status": "ok", "config": config}))
    page, said = report(root)
    assert "Rerun on: AMD EPYC, 2 cores, no native bf16; host vm, machine not recorded." in page
    assert "Trained in: `32-true` (2 jobs), not recorded (1: run before jobs wrote it)." in page  # the floor: none
    assert said == ("2 of 3 compared columns reproduce (identical or within the committed spread); 1 do not; 1 cannot "
                    "be compared")
    assert "| `gt` | 1.00 ± 0.00 (3) | 1.00 ± 0.00 (3) | identical | – |" in page
    assert "| `ae` | 12.0 ± 1.0 (3) | 11.0 ± 1.0 (3) | within the committed spread | 300 |" in page
    assert "| `vae` | 61.0 ± 1.0 (3) | 51.0 ± 1.0 (3) | **outside** the committed spread (10.0 committed std) | 100 |" \
        in page
    assert "| `toy` | 2.00 ± 0.00 (3) | – | not committed | – |" in page
    assert ("Job time 1200 s over 6 jobs (each job's `wall_time_s`); costliest: ae 900 s over 3 jobs (75 %), vae 300 s "
            "over 3 jobs (25 %).") in page
    assert "## table2\n\nNo results yet" in page
    assert main([str(root)]) == 0 and (root / "reproduce.md").read_text() == page
    assert main([str(root), "--out", str(tmp_path / "copy.md")]) == 0 and (tmp_path / "copy.md").read_text() == page
    assert main([str(tmp_path)]) == 2


def test_a_killed_run_keeps_its_wall_time_to_its_last_beat(tmp_path):
    """A process that writes its piece every 0.2 s is killed (SIGKILL: no finally runs); its file says what it ran
    to its last beat, status calls it killed once the beats stop, and adopting it counts it once."""
    import signal
    import time

    from sweeps.wallclock import adopt, live_line, read

    path = tmp_path / "piece.json"
    code = ("import sys, time; from sweeps.wallclock import PieceClock; parts = []; "
            f"c = PieceClock({str(path)!r}, parts, every=0.2).start(); parts.append('table4'); time.sleep(60)")
    proc = subprocess.Popen([sys.executable, "-c", code], cwd=ROOT)
    try:
        deadline = time.time() + 60
        while time.time() < deadline and (read(path) or {}).get("wall_s", 0) < 1.0:
            time.sleep(0.1)
        live = read(path)
        assert live is not None and live["wall_s"] >= 1.0 and live["parts"] == ["table4"], live
        assert live_line(path).startswith("[status] this run of the command: "), live_line(path)
    finally:
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=30)
    last = read(path)
    assert last["rc"] is None and last["ended"] is None  # it never stopped itself
    line = live_line(path, now=last["beat"] + 1.0)
    assert line.startswith("[status] a run that was killed (no beat since ") and "(table4)" in line, line
    piece = adopt(path, known=[])
    assert piece["rc"] == "killed" and piece["wall_s"] == last["wall_s"] and piece["ended"] and "beat" not in piece
    assert adopt(path, known=[piece]) is None  # recorded already: not counted twice


def test_a_piece_that_stops_itself_records_its_exit_status(tmp_path):
    from sweeps.wallclock import PieceClock, read

    parts = []
    clock = PieceClock(tmp_path / "piece.json", parts, every=30).start()
    parts.append("table1")
    assert read(tmp_path / "piece.json")["parts"] == []  # written at the start, before any part
    record = clock.stop(0)
    assert record["rc"] == 0 and record["parts"] == ["table1"] and record["ended"] and "beat" not in record
    assert record["machine"]["cores"] >= 1 and record["wall_s"] >= 0
    clock.beat()  # stopped: no beat overwrites the final record
    assert read(tmp_path / "piece.json")["parts"] == []
    clock.remove()
    assert not (tmp_path / "piece.json").exists()


def test_status_names_the_machines_of_the_pieces_and_the_run_in_progress(tmp_path):
    import time

    from sweeps.benchmark import status_lines

    epyc = {"cpu": "AMD EPYC", "cores": 2, "bf16_native": False}
    (tmp_path / "benchmark.json").write_text(json.dumps({"name": "b", "columns": "all", "profile": "cpu", "parts": [],
        "pieces": [{"wall_s": 2728.3, "parts": ["table1"], "rc": 0, "host": "vm"},  # recorded before machine was
                   {"wall_s": 3600.0, "parts": ["table4"], "rc": "killed", "host": "vm", "machine": epyc}]}))
    (tmp_path / "piece.json").write_text(json.dumps({"id": "x", "started": "2026-12-24T09:00:00", "wall_s": 120.0,
                                                     "parts": ["table4"], "beat": time.time(), "every_s": 60}))
    lines = status_lines(tmp_path)
    assert lines[-2] == ("[status] benchmark measured so far: 1.8 h over 2 run(s) of the command (45 min: table1, "
                         "60 min: table4 (killed); AMD EPYC, 2 cores, no native bf16; host vm)"), lines[-2]
    assert lines[-1] == "[status] this run of the command: 2 min so far (table4; since 2026-12-24T09:00:00)", lines[-1]
