"""The faults a shared machine brings, each as the user meets it (issue 36): two sweeps into one folder (the lock),
a dataset changed under a finished sweep (results name their data), and a full disk (atomic result files, one line);
then two met while running the benchmark: a mistyped word (one line, before any work) and a second stop signal (the
stop runs to its end). The kill -9 battery is ``bench/bench_faults.py``."""

from __future__ import annotations

import errno
import json
import os
import resource
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml

from srl.files import WriteError, atomic_target, write_json
from sweeps.collect import collect
from sweeps.folders import CollectError
from sweeps.lock import LOCK_FILE, SweepLock
from sweeps.status import status_lines
from sweeps.stopping import STOP_SIGNALS, LossyStream, Stopped, catch_stops, raise_stopped, restore

ROOT = Path(__file__).resolve().parent.parent
GT_ONLY = ["smoke", "columns=ground_truth"]  # the smoke sweep's ground-truth column: a real sweep in seconds


def _env() -> dict:
    return dict(os.environ, OMP_NUM_THREADS="1", WANDB_MODE="offline")


def _sweep(args: list[str], timeout: int = 300) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "sweeps.run", *args], cwd=ROOT, env=_env(), capture_output=True,
                          text=True, timeout=timeout)


def _one_error_line(p: subprocess.CompletedProcess) -> str:
    lines = p.stderr.strip().splitlines()
    assert p.returncode == 2 and len(lines) == 1 and lines[0].startswith("sweeps.run: error: "), p.stderr[-3000:]
    return lines[0]


# ------------------------------------------------------------------------------------------ 1. one writer per folder
def test_a_second_sweep_into_a_held_folder_is_refused_in_one_line(tmp_path, data_root, tiny_button_dir):
    sweep = tmp_path / "sweep"
    with SweepLock(sweep, "the first sweep (this test)") as lock:
        assert lock.acquire() is None
        line = _one_error_line(_sweep([*GT_ONLY, f"data_root={data_root}", f"sweep_dir={sweep}", "lr=0.005"]))
        assert "in use by another sweep" in line and f"pid {os.getpid()}" in line and "the first sweep" in line
        assert not (sweep / "sweep.json").exists()  # refused before it read or wrote anything
        status = subprocess.run([sys.executable, "-m", "sweeps.run", "status", f"sweep_dir={sweep}"], cwd=ROOT,
                                env=_env(), capture_output=True, text=True, timeout=60)
        assert "no sweep.json" in status.stderr  # status reads the folder while it is held: no lock asked
    p = _sweep([*GT_ONLY, f"data_root={data_root}", f"sweep_dir={sweep}"])
    assert p.returncode == 0, p.stdout[-2000:] + p.stderr[-2000:]
    assert (sweep / LOCK_FILE).read_text() == ""  # let go when the sweep ended


@pytest.mark.slow  # tens of seconds on 2 cores: keeps the default suite under ~10 min (`make test-slow` runs it)
def test_two_sweeps_started_together_one_runs_one_is_refused(tmp_path, data_root, tiny_button_dir):
    """The fault as a user met it: the same smoke sweep started twice into one folder, the second with lr=0.005."""
    sweep = tmp_path / "sweep"
    first = subprocess.Popen([sys.executable, "-m", "sweeps.run", *GT_ONLY, f"data_root={data_root}",
                              f"sweep_dir={sweep}"], cwd=ROOT, env=_env(), stdout=subprocess.PIPE,
                             stderr=subprocess.PIPE, text=True)
    deadline = time.time() + 60
    while not ((sweep / LOCK_FILE).exists() and (sweep / LOCK_FILE).read_text()) and time.time() < deadline:
        time.sleep(0.05)  # the first one holds the folder from its first instant, before any job folder exists
    second = _sweep([*GT_ONLY, f"data_root={data_root}", f"sweep_dir={sweep}", "lr=0.005"])
    out, err = first.communicate(timeout=300)
    assert first.returncode == 0, out[-2000:] + err[-2000:]
    assert "in use by another sweep" in _one_error_line(second)
    config = yaml.safe_load(next(sweep.glob("*/.hydra/config.yaml")).read_text())
    assert config["lr"] == 0.001  # the refused sweep changed nothing


def test_a_stale_lock_is_taken_over_and_said(tmp_path, data_root, tiny_button_dir):
    sweep = tmp_path / "sweep"
    gone = subprocess.Popen(["true"])
    gone.wait()
    sweep.mkdir()
    (sweep / LOCK_FILE).write_text(json.dumps({"pid": gone.pid, "host": os.uname().nodename, "started": 0,
                                               "command": "python -m sweeps.run smoke (killed with -9)"}))
    p = _sweep([*GT_ONLY, f"data_root={data_root}", f"sweep_dir={sweep}", "dry_run=true"])
    assert p.returncode == 0, p.stderr[-2000:]
    assert f"took over the lock of pid {gone.pid}" in p.stdout and "that process is gone" in p.stdout


def test_a_lock_is_refused_while_a_job_of_the_folder_still_runs(tmp_path):
    sweep = tmp_path / "sweep"
    job = sweep / "0_priors5_freeze3_s0"
    job.mkdir(parents=True)
    sleeper = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    try:
        from sweeps.folders import write_pid_file

        write_pid_file(job, sleeper.pid)
        with pytest.raises(Exception, match=r"job\(s\) of an earlier sweep still running: 0_priors5_freeze3_s0"):
            SweepLock(sweep, "x").acquire()
    finally:
        sleeper.kill()
        sleeper.wait()
    with SweepLock(sweep, "x") as lock:  # the job is gone: taken
        assert lock.acquire() is None


# ------------------------------------------------------------------------------------------ 2. results name their data
@pytest.mark.slow  # tens of seconds on 2 cores: keeps the default suite under ~10 min (`make test-slow` runs it)
def test_a_changed_dataset_under_a_finished_sweep_is_refused(tmp_path, tiny_button_dir):
    data_root = tmp_path / "data"  # its own copy of the tiny preset: regenerated below
    sweep = tmp_path / "sweep"
    args = [*GT_ONLY, f"data_root={data_root}", f"sweep_dir={sweep}"]
    p = _sweep(args)
    assert p.returncode == 0, p.stdout[-2000:] + p.stderr[-2000:]
    dataset = data_root / "tiny_button-64px"
    before = json.loads((dataset / "dataset.json").read_text())["checksums"]["data"]
    metrics = json.loads(next(sweep.glob("*/metrics.json")).read_text())
    assert metrics["config"]["data_checksum"] == before and metrics["config"]["scene_version"] >= 1
    assert json.loads((sweep / "sweep.json").read_text())["data_checksum"] == before

    subprocess.run([sys.executable, "-m", "sim.generate", "dataset=tiny_button", f"data_root={data_root}", "seed=5",
                    "overwrite=true", "workers=1"], cwd=ROOT, env=_env(), check=True, capture_output=True)
    after = json.loads((dataset / "dataset.json").read_text())["checksums"]["data"]
    assert after != before
    line = _one_error_line(_sweep(args))
    assert "made on other data than the dataset on disk" in line and "0_ground_truth_s0" in line
    assert before[:12] in line and after[:12] in line and "rerun=changed" in line
    assert any("NOT the dataset on disk" in x for x in status_lines(sweep))
    p = _sweep([*args, "rerun=changed"])  # rerun on the data now on disk
    assert p.returncode == 0, p.stdout[-2000:] + p.stderr[-2000:]
    assert json.loads(next(sweep.glob("*/metrics.json")).read_text())["config"]["data_checksum"] == after
    assert any("= the dataset on disk" in x for x in status_lines(sweep))


def _job(sweep: Path, name: str, column: str, seed: int, checksum: str | None) -> None:
    d = sweep / name
    (d / ".hydra").mkdir(parents=True)
    (d / ".hydra" / "overrides.yaml").write_text(yaml.safe_dump([f"experiment=cols/{column}", f"seed={seed}"]))
    config = {"data_checksum": checksum} if checksum else {}
    (d / "metrics.json").write_text(json.dumps({"status": "ok", "config": config, "val": {"knn_mse": 0.5}}))


def test_collect_refuses_jobs_made_on_different_data(tmp_path):
    (tmp_path / "sweep.json").write_text(json.dumps({"name": "t", "table": None, "dataset": "d", "profile": "cpu",
                                                     "columns": [{"column": "supervised"}], "seeds": [0, 1, 2]}))
    _job(tmp_path, "0_s", "supervised", 0, "a" * 64)
    _job(tmp_path, "1_s", "supervised", 1, "b" * 64)
    _job(tmp_path, "2_s", "supervised", 2, None)  # written before results named their data: unknown, never refused
    with pytest.raises(CollectError, match=r"jobs made on different data: checksum aaaaaaaaaaaa… \(1 job: "
                                           r"supervised s0\); checksum bbbbbbbbbbbb… \(1 job: supervised s1\)"):
        collect(tmp_path, draw=False)
    assert not (tmp_path / "results.csv").exists()
    summary = collect(tmp_path, draw=False, mixed_data=True)
    assert summary["ok"] == 3 and "1 job with no recorded checksum (unknown" in summary["data"]["text"]
    (tmp_path / "1_s" / "metrics.json").unlink()
    _job(tmp_path, "1_t", "supervised", 1, "a" * 64)
    assert "Data: checksum aaaaaaaaaaaa… (2 jobs)" in Path(collect(tmp_path, draw=False)["results_md"]).read_text()


# ------------------------------------------------------------------------------------------ 3. a full disk
def test_a_failed_write_leaves_the_old_file_and_no_partial_one(tmp_path, monkeypatch):
    path = tmp_path / "metrics.json"
    write_json(path, {"status": "ok", "v": 1})

    def full(self, *a, **kw):
        raise OSError(errno.ENOSPC, "No space left on device", str(self))

    monkeypatch.setattr(Path, "write_text", full)
    with pytest.raises(WriteError, match=r"metrics\.json: No space left on device \(writing the run's metrics\)"):
        write_json(path, {"status": "ok", "v": 2}, "the run's metrics")
    monkeypatch.undo()
    assert json.loads(path.read_text()) == {"status": "ok", "v": 1}  # the old file, whole
    assert sorted(p.name for p in tmp_path.iterdir()) == ["metrics.json"]  # no temporary left
    with pytest.raises(KeyError), atomic_target(tmp_path / "x.npz") as tmp:  # any error: the temporary goes
        tmp.write_bytes(b"half")
        raise KeyError("boom")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["metrics.json"]


def test_srl_train_on_a_full_disk_is_one_line_and_leaves_no_partial_file(tmp_path, tiny_button_dir):
    """A file-size limit (RLIMIT_FSIZE, the checkpoint is larger) stands in for a full disk without a mount: the
    checkpoint cannot be written. One line naming it, a non-zero exit, and every result file whole."""
    run = tmp_path / "run"
    limit = 1 << 20  # 1 MiB: the logs and metrics.json fit, the 6.5 MB checkpoint does not

    def small_disk():
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)  # a write past the limit fails with EFBIG instead of a kill
        resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))

    p = subprocess.run([sys.executable, "-m", "srl.run.cli", f"dataset.dir={tiny_button_dir}", "dataset=tiny_button",
                        "debug=fast", "callbacks.viewer=false", f"hydra.run.dir={run}"], cwd=ROOT, env=_env(),
                       capture_output=True, text=True, timeout=300, preexec_fn=small_disk)
    lines = p.stderr.strip().splitlines()
    assert p.returncode == 2 and lines[-1].startswith("srl-train: error: "), p.stderr[-3000:]
    assert ".ckpt: File too large (writing a checkpoint)" in lines[-1] and "Traceback" not in p.stderr
    assert not list(run.rglob(".*.tmp-*"))  # no temporary left
    assert not list(run.rglob("*.ckpt"))  # no partial checkpoint
    record = json.loads((run / "metrics.json").read_text())  # the failure record, whole
    assert record["status"] == "failed" and "File too large" in record["error"]


# ------------------------------------------------------------------------------------------ 4. what a user mistypes
@pytest.mark.parametrize("args", [["benchmark", "status", "columns=all"], ["smoke", "status"],
                                  ["smoke", "seed=0", "oops"]])
def test_a_word_that_is_not_key_value_is_refused_before_any_work(args, tmp_path):
    """``benchmark status ...`` (for ``status sweep_dir=DIR``) once started the benchmark and handed ``status`` to the
    jobs as a Hydra override, which refused it only in the table-4 sweep, after the RL part had begun. A word that is
    neither an option nor an override is now one line, before any folder is made."""
    sweep = tmp_path / "sweep"
    p = _sweep([*args, f"sweep_dir={sweep}"], timeout=60)
    line = _one_error_line(p)
    word = args[-1] if args[-1] == "oops" else "status"
    assert f"'{word}': not key=value" in line, line
    assert ("python -m sweeps.run status sweep_dir=DIR" in line) == (word == "status"), line
    assert not sweep.exists()


# ------------------------------------------------------------------------------------------ 5. a stop is not cut short
def test_a_second_stop_signal_does_not_cut_the_stop_short():
    """The handler sweeps install (``raise_stopped``) turns the first SIGTERM / SIGINT into ``Stopped`` and makes
    the ones that follow do nothing, so the stopping code runs to its end (a second SIGTERM had cut an RL sweep's stop
    short: no interruption records, a stale job.pid, exit 1). The handler left is a Python function, not SIG_IGN
    (which a child started meanwhile would inherit); the sweep restores its own handlers when it returns."""
    before = catch_stops()
    reached = []
    try:
        with pytest.raises(Stopped) as stopped:
            os.kill(os.getpid(), signal.SIGTERM)
            time.sleep(1)  # the handler runs here
        assert stopped.value.signum == signal.SIGTERM
        for s in (signal.SIGTERM, signal.SIGINT):  # the stop under way: both land, nothing is raised
            os.kill(os.getpid(), s)
            time.sleep(0.05)
        reached.append("the end of the stop")
        # the signals it caught (not SIGHUP under nohup, which stays ignored: test_sighup_stops_a_sweep_unless_...)
        assert all(callable(signal.getsignal(s)) and signal.getsignal(s) is not raise_stopped for s in before)
    finally:
        restore(before)
    assert reached == ["the end of the stop"]


def test_sighup_stops_a_sweep_unless_nohup_ignores_it():
    """SIGHUP (a closed terminal) is a stop signal like SIGTERM; under ``nohup`` (SIGHUP ignored) it stays ignored."""
    old = signal.signal(signal.SIGHUP, signal.SIG_DFL)
    try:
        before = catch_stops()
        assert signal.getsignal(signal.SIGHUP) is raise_stopped and set(before) == set(STOP_SIGNALS)
        restore(before)
        signal.signal(signal.SIGHUP, signal.SIG_IGN)
        before = catch_stops()
        assert signal.getsignal(signal.SIGHUP) is signal.SIG_IGN and signal.SIGHUP not in before
        assert signal.getsignal(signal.SIGTERM) is raise_stopped
        restore(before)
    finally:
        signal.signal(signal.SIGHUP, old)


def test_output_whose_reader_is_gone_is_dropped_not_raised():
    """A sweep's stdout is a pipe whose reader closed (``| head``): the write that fails (EPIPE) is dropped, the
    stream's descriptor then points at /dev/null, and every later write and flush succeeds quietly."""
    read, write = os.pipe()
    raw = os.fdopen(write, "w")
    out = LossyStream(raw)
    out.write("first line\n")
    out.flush()
    assert os.read(read, 100) == b"first line\n"
    os.close(read)  # the reader goes
    old = signal.signal(signal.SIGPIPE, signal.SIG_IGN)  # as Python sets it: EPIPE, not a kill
    try:
        assert out.write("second line\n") == len("second line\n")
        out.flush()
        assert out.lost
        assert os.path.samestat(os.fstat(raw.fileno()), os.stat(os.devnull))
        print("third line", file=out, flush=True)
        raw.close()
    finally:
        signal.signal(signal.SIGPIPE, old)


@pytest.mark.slow  # about 20 s on 2 cores: keeps the default suite under ~10 min (`make test-slow` runs it)
def test_a_table_sweep_whose_reader_is_gone_runs_to_its_end(tmp_path, data_root, tiny_button_dir):
    """``python -m sweeps.run smoke ... | head -1``: the sweep's output pipe closes after its first line; the sweep
    (whose next echo of its jobs' output once raised BrokenPipeError, leaving the multirun with no sweep) runs to
    its end: exit 0, every job ok, results.csv written."""
    sweep = tmp_path / "sweep"
    proc = subprocess.Popen([sys.executable, "-m", "sweeps.run", *GT_ONLY, f"data_root={data_root}",
                             f"sweep_dir={sweep}"], cwd=ROOT, env=_env(), stdout=subprocess.PIPE,
                            stderr=subprocess.DEVNULL)
    assert proc.stdout.readline().startswith(b"[sweep]")
    proc.stdout.close()
    assert proc.wait(timeout=300) == 0
    assert (sweep / "results.csv").is_file()
    assert json.loads((sweep / "sweep.json").read_text())["returncode"] == 0
    states = [json.loads(m.read_text())["status"] for m in sweep.glob("*/metrics.json")]
    assert states and set(states) == {"ok"}, states
