"""srl-generate end to end (real PyBullet, real CLI in a subprocess): presets, determinism, skip/overwrite."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from sim.dataset_reader import load_dataset
from sim.format import DatasetError
from sim.record import episode_seeds, generate_dataset

ROOT = Path(__file__).resolve().parent.parent
PRESETS = {  # preset -> (scene, episodes, steps)
    "tiny_mobile": ("mobile_robot", 3, 12),
    "tiny_button": ("static_button_distractors", 4, 16),
    "tiny_complex": ("complex_3d", 3, 16),
    "tiny_colorful": ("colorful75", 3, 16),
}


def _cli(tmp: Path, *overrides: str) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONPATH": str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", "")}
    cmd = [sys.executable, "-m", "sim.generate", f"data_root={tmp}", f"hydra.run.dir={tmp}/hydra", *overrides]
    return subprocess.run(cmd, cwd=tmp, env=env, capture_output=True, text=True, timeout=300)


@pytest.fixture(scope="module")
def cli_root(tmp_path_factory) -> Path:
    return tmp_path_factory.mktemp("cli")


@pytest.mark.parametrize("preset", list(PRESETS))
def test_cli_generates_preset(preset, cli_root):
    scene, episodes, steps = PRESETS[preset]
    res = _cli(cli_root, f"dataset={preset}", "workers=1", "progress=false")
    assert res.returncode == 0, res.stderr[-3000:]
    out = cli_root / f"{preset}-64px"
    assert str(out) in res.stdout and "rewards {" in res.stdout and "frames/s" in res.stdout
    ds = load_dataset(out, verify_checksums=True)
    assert ds.meta["scene"] == scene and ds.meta["name"] == preset
    assert ds.num_frames == episodes * steps and ds.num_episodes == episodes
    assert ds.frames.shape == (episodes * steps, 64, 64, 3)
    assert ds.meta["generator"]["seed"] == 0
    assert (out / "preview.png").stat().st_size > 1000
    assert not [p for p in cli_root.iterdir() if p.name.startswith(".")]


def test_cli_relative_data_root(tmp_path):
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    cmd = [sys.executable, "-m", "sim.generate", "dataset=tiny_mobile", "data_root=rel/data", "workers=1",
           "preview=false", "progress=false", "episodes=2", "steps=3"]
    res = subprocess.run(cmd, cwd=tmp_path, env=env, capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stderr[-3000:]
    ds = load_dataset(tmp_path / "rel" / "data" / "tiny_mobile-64px")
    assert ds.num_frames == 6 and not (ds.path / "preview.png").exists()


def test_cli_errors(tmp_path):
    res = _cli(tmp_path, "dataset=no_such_dataset")
    assert res.returncode != 0 and "no_such_dataset" in res.stderr
    res = _cli(tmp_path, "dataset=tiny_mobile", "episodes=0")
    assert res.returncode == 2 and "srl-generate: error: episodes must be an integer >= 1" in res.stderr
    res = _cli(tmp_path, "dataset=tiny_mobile", "image_size=8")
    assert res.returncode == 2 and "srl-generate: error: image_size must be an integer >= 16" in res.stderr


def test_cli_refuses_an_image_size_srl_train_cannot_use(tmp_path):
    """srl-train needs a multiple of 32 (srl.run.config.check_config): srl-generate refuses the others up front."""
    res = _cli(tmp_path, "dataset=tiny_mobile", "image_size=50", "workers=1")
    lines = res.stderr.strip().splitlines()
    assert res.returncode == 2 and len(lines) == 1, res.stderr
    assert lines[0].startswith("srl-generate: error: image_size must be a multiple of 32 (>= 32)") and "50" in lines[0]
    assert not (tmp_path / "tiny_mobile-50px").exists()


def test_bad_arguments(tmp_path):
    for kwargs, msg in (({"scene": "nope"}, "unknown scene 'nope'"), ({"episodes": 0}, "episodes"),
                        ({"steps": 1}, "steps"), ({"image_size": 15}, "image_size"), ({"workers": 0}, "workers")):
        args = {"scene": "mobile_robot", "out_dir": tmp_path / "x", "episodes": 2, "steps": 3, **kwargs}
        with pytest.raises(ValueError, match=msg):
            generate_dataset(**args)
    assert not (tmp_path / "x").exists()


def test_seeds_are_per_episode():
    a, rng_a = episode_seeds(0, 3)
    b, rng_b = episode_seeds(0, 3)
    assert a == b and rng_a.random() == rng_b.random()
    assert episode_seeds(0, 4)[0] != a and episode_seeds(1, 3)[0] != a


def _mobile(out, **kw):
    args = {"episodes": 3, "steps": 10, "image_size": 32, "seed": 0, "workers": 1, "quiet": True, **kw}
    return load_dataset(generate_dataset("mobile_robot", out, **args))


def test_determinism_and_seed(tmp_path):
    a = _mobile(tmp_path / "a").meta["checksums"]["data"]
    b = _mobile(tmp_path / "b").meta["checksums"]["data"]
    c = _mobile(tmp_path / "c", seed=1).meta["checksums"]["data"]
    assert a == b != c


def test_workers_do_not_change_the_data(cli_root, tmp_path):
    """Two worker processes record the tiny_button preset exactly as the single-process CLI run did."""
    ref = cli_root / "tiny_button-64px"
    if not ref.exists():
        assert _cli(cli_root, "dataset=tiny_button", "workers=1", "progress=false").returncode == 0
    out = generate_dataset("static_button_distractors", tmp_path / "w2", episodes=4, steps=16, image_size=64,
                           seed=0, workers=2, quiet=True)
    assert load_dataset(out).meta["checksums"]["data"] == load_dataset(ref).meta["checksums"]["data"]


def test_mobile_workers_match(tmp_path):
    one = _mobile(tmp_path / "one", episodes=5).meta["checksums"]["data"]
    two = _mobile(tmp_path / "two", episodes=5, workers=2).meta["checksums"]["data"]
    assert one == two


def test_exists_skipping_and_overwrite(tmp_path, capsys):
    out = tmp_path / "ds"
    first = _mobile(out)
    mtime = (out / "frames.npy").stat().st_mtime_ns
    capsys.readouterr()
    generate_dataset("mobile_robot", out, episodes=3, steps=10, image_size=32, seed=0, workers=2)
    assert "exists, skipping" in capsys.readouterr().out
    assert (out / "frames.npy").stat().st_mtime_ns == mtime
    with pytest.raises(DatasetError, match=r"seed=0 \(now 1\).*pass overwrite=true"):
        _mobile(out, seed=1)
    second = _mobile(out, seed=1, overwrite=True)
    assert second.meta["checksums"]["data"] != first.meta["checksums"]["data"]
    assert second.meta["generator"]["seed"] == 1
    assert [p.name for p in tmp_path.iterdir()] == ["ds"]
    (out / "arrays.npz").unlink()  # a broken folder is not silently reused
    with pytest.raises(DatasetError, match="not a valid dataset.*overwrite=true"):
        _mobile(out, seed=1)
    assert _mobile(out, seed=1, overwrite=True).meta["checksums"]["data"] == second.meta["checksums"]["data"]
    # overwrite=true regenerates an intact dataset with the same config too (e.g. after a scene change)
    mtime = (out / "frames.npy").stat().st_mtime_ns
    capsys.readouterr()
    _mobile(out, seed=1, overwrite=True, quiet=False)
    assert "overwriting" in capsys.readouterr().out and (out / "frames.npy").stat().st_mtime_ns != mtime


def test_preview_cli(tmp_path):
    out = generate_dataset("mobile_robot", tmp_path / "ds", episodes=2, steps=5, image_size=32, quiet=True)
    png = tmp_path / "sheet.png"
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    res = subprocess.run([sys.executable, "-m", "sim.preview", str(out), "-o", str(png), "--frames", "3"],
                         capture_output=True, text=True, env=env, timeout=120)
    assert res.returncode == 0, res.stderr
    from PIL import Image

    with Image.open(png) as im:
        assert im.size == (4 + 3 * 132, 4 + 2 * (128 + 14 + 4))


def test_a_dataset_from_an_older_scene_version_needs_overwrite(tmp_path, monkeypatch):
    """Bumping a scene's SCENE_VERSION makes its existing datasets differ from the config."""
    import sim.scenes.mobile_robot as mobile

    out = tmp_path / "ds"
    _mobile(out)
    monkeypatch.setattr(mobile, "SCENE_VERSION", 7, raising=False)
    with pytest.raises(DatasetError, match=r"scene_version=1 \(now 7\).*pass overwrite=true"):
        _mobile(out)
    assert _mobile(out, overwrite=True).meta["generator"]["scene_version"] == 7
