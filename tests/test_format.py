"""Dataset format v1: round trip and every reader error path (no PyBullet needed)."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pytest

from sim.dataset_reader import load_dataset
from sim.dataset_writer import DatasetWriter, write_dataset
from sim.format import DatasetError, data_checksum

TABLE = np.array([[0.1, 0.0], [0.0, 0.1], [-0.1, 0.0]], np.float32)


def _tiny(episodes=3, steps=5, size=16, seed=0):
    rng = np.random.default_rng(seed)
    n = episodes * steps
    frames = rng.integers(0, 256, (n, size, size, 3), dtype=np.uint8)
    episode = np.repeat(np.arange(episodes), steps).astype(np.int32)
    step = np.tile(np.arange(steps), episodes).astype(np.int32)
    action_id = rng.integers(0, len(TABLE), n).astype(np.int64)
    action_id[step == steps - 1] = -1
    action = np.where(action_id[:, None] >= 0, TABLE[np.maximum(action_id, 0)], 0).astype(np.float32)
    arrays = {
        "episode": episode, "step": step, "action": action, "action_id": action_id,
        "reward": rng.choice([-1.0, 0.0, 1.0], n).astype(np.float32),
        "state": rng.normal(size=(n, 2)).astype(np.float32),
        "extra_target": rng.normal(size=(n, 3)).astype(np.float32),
    }
    meta = {"name": "t", "scene": "test", "generator": {"seed": seed}, "state_dim": 2, "state_names": ["x", "y"],
            "action_kind": "discrete", "action_dim": 2, "action_table": TABLE.tolist(),
            "reward_meaning": {"1": "a", "0": "b", "-1": "c"},
            "reference_points": {"p": {"point": [0, 0], "tolerance": [0.1, 0.1]}}, "camera": {}}
    return frames, arrays, meta


@pytest.fixture()
def ds_dir(tmp_path) -> Path:
    frames, arrays, meta = _tiny()
    return write_dataset(tmp_path / "ds", frames, arrays, meta)


def _rewrite_arrays(path: Path, **changes):
    with np.load(path / "arrays.npz") as z:
        arrays = {k: z[k] for k in z.files}
    arrays.update(changes)
    np.savez(path / "arrays.npz", **arrays)


def _edit_meta(path: Path, fn):
    meta = json.loads((path / "dataset.json").read_text())
    fn(meta)
    (path / "dataset.json").write_text(json.dumps(meta))


def test_round_trip(tmp_path):
    frames, arrays, meta = _tiny()
    out = write_dataset(tmp_path / "ds", frames, arrays, meta)
    for mmap in (True, False):
        ds = load_dataset(out, mmap=mmap, verify_checksums=True)
        assert isinstance(ds.frames, np.memmap) == mmap
        np.testing.assert_array_equal(ds.frames, frames)
        for k, v in arrays.items():
            np.testing.assert_array_equal(ds.arrays[k], v)
            assert ds.arrays[k].dtype == v.dtype
    assert ds.num_frames == 15 and ds.num_episodes == 3 and ds.meta["image_size"] == 16
    assert ds.meta["steps_per_episode"] == 5 and ds.meta["schema_version"] == 1
    assert {k for k in ds.arrays if k.startswith("extra_")} == {"extra_target"}
    assert ds.episode_starts.tolist() == [0, 5, 10, 15]
    assert ds.meta["checksums"]["data"] == ds.data_checksum() == data_checksum(frames, arrays)
    assert ds.meta["arrays"]["state"] == {"shape": [15, 2], "dtype": "float32"}
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]  # no temporary folder left


def test_interrupted_write_leaves_nothing_valid(tmp_path):
    frames, arrays, meta = _tiny()
    target = tmp_path / "ds"
    with pytest.raises(RuntimeError), DatasetWriter(target, num_frames=15, image_size=16) as w:
        w.add_episode(frames[:5], {k: v[:5] for k, v in arrays.items()})
        (tmp_dir,) = [p for p in tmp_path.iterdir() if p.name.startswith(".ds.tmp")]
        with pytest.raises(DatasetError, match="dataset.json: missing"):
            load_dataset(tmp_dir)  # half written: not loadable
        raise RuntimeError("crash in the middle")
    assert list(tmp_path.iterdir()) == []
    # committing too early is refused as well
    with DatasetWriter(target, num_frames=15, image_size=16) as w:
        w.add_episode(frames[:5], {k: v[:5] for k, v in arrays.items()})
        with pytest.raises(DatasetError, match="got 5 frames, announced 15"):
            w.commit(meta)
    assert list(tmp_path.iterdir()) == []


def test_exists_and_overwrite(ds_dir):
    frames, arrays, meta = _tiny(seed=1)
    with pytest.raises(DatasetError, match="already exists"):
        write_dataset(ds_dir, frames, arrays, meta)
    write_dataset(ds_dir, frames, arrays, meta, overwrite=True)
    assert load_dataset(ds_dir).meta["checksums"]["data"] == data_checksum(frames, arrays)
    assert [p.name for p in ds_dir.parent.iterdir()] == ["ds"]


def test_missing_folder_and_files(ds_dir, tmp_path):
    with pytest.raises(DatasetError, match="nope: dataset folder not found"):
        load_dataset(tmp_path / "nope")
    for name in ("dataset.json", "frames.npy", "arrays.npz"):
        d = tmp_path / f"copy_{name}"
        shutil.copytree(ds_dir, d)
        (d / name).unlink()
        with pytest.raises(DatasetError, match=rf"{name}: missing"):
            load_dataset(d)


def test_truncated_frames(ds_dir):
    data = (ds_dir / "frames.npy").read_bytes()
    (ds_dir / "frames.npy").write_bytes(data[:-100])
    with pytest.raises(DatasetError, match=r"frames.npy: truncated"):
        load_dataset(ds_dir, verify_checksums=False)
    (ds_dir / "frames.npy").write_bytes(b"garbage")
    with pytest.raises(DatasetError, match=r"frames.npy: not a readable .npy file"):
        load_dataset(ds_dir)


def test_frames_shape_mismatch(ds_dir):
    np.save(ds_dir / "frames.npy", np.zeros((14, 16, 16, 3), np.uint8))
    with pytest.raises(DatasetError, match=r"frames.npy: shape \(14, 16, 16, 3\), expected \(15, 16, 16, 3\)"):
        load_dataset(ds_dir)
    np.save(ds_dir / "frames.npy", np.zeros((15, 16, 16, 3), np.float32))
    with pytest.raises(DatasetError, match=r"frames.npy: dtype float32, expected uint8"):
        load_dataset(ds_dir)


def test_wrong_dtype(ds_dir):
    with np.load(ds_dir / "arrays.npz") as z:
        state = z["state"]
    _rewrite_arrays(ds_dir, state=state.astype(np.float64))
    with pytest.raises(DatasetError, match=r"arrays.npz: 'state' has dtype float64, expected float32"):
        load_dataset(ds_dir)


def test_nan_state(ds_dir):
    with np.load(ds_dir / "arrays.npz") as z:
        state = z["state"].copy()
    state[7, 1] = np.nan
    _rewrite_arrays(ds_dir, state=state)
    with pytest.raises(DatasetError, match=r"arrays.npz: 'state' has NaN/inf values in 1 frames \(first: 7\)"):
        load_dataset(ds_dir)


def test_inconsistent_lengths_and_steps(ds_dir, tmp_path):
    d = tmp_path / "short"
    shutil.copytree(ds_dir, d)
    with np.load(d / "arrays.npz") as z:
        reward = z["reward"]
        step = z["step"].copy()
    _rewrite_arrays(d, reward=reward[:-1])
    with pytest.raises(DatasetError, match=r"'reward' has shape \(14,\), expected 15 rows"):
        load_dataset(d)
    step[3] = 7
    _rewrite_arrays(ds_dir, step=step)
    with pytest.raises(DatasetError, match=r"'step' must count 0, 1, ... within every episode"):
        load_dataset(ds_dir)


def test_bad_schema_version_and_keys(ds_dir):
    _edit_meta(ds_dir, lambda m: m.update(schema_version=2))
    with pytest.raises(DatasetError, match=r"dataset.json: schema_version is 2, this reader understands 1"):
        load_dataset(ds_dir)
    _edit_meta(ds_dir, lambda m: (m.update(schema_version=1), m.pop("reward_meaning")))
    with pytest.raises(DatasetError, match=r"dataset.json: missing keys reward_meaning"):
        load_dataset(ds_dir)
    (ds_dir / "dataset.json").write_text("{not json")
    with pytest.raises(DatasetError, match=r"dataset.json: not valid JSON"):
        load_dataset(ds_dir)


def test_checksum_mismatch(ds_dir):
    path = ds_dir / "frames.npy"
    data = bytearray(path.read_bytes())
    data[-1] ^= 0xFF  # same size, one pixel changed
    path.write_bytes(bytes(data))
    with pytest.raises(DatasetError, match=r"frames.npy: sha256 checksum mismatch"):
        load_dataset(ds_dir)  # default: small files are hashed
    ds = load_dataset(ds_dir, verify_checksums=False)  # explicit opt-out still loads
    assert ds.data_checksum() != ds.meta["checksums"]["data"]


def test_action_table_consistency(ds_dir):
    with np.load(ds_dir / "arrays.npz") as z:
        action = z["action"].copy()
    action[0] += 0.5
    _rewrite_arrays(ds_dir, action=action)
    with pytest.raises(DatasetError, match=r"'action' rows differ from action_table\[action_id\]"):
        load_dataset(ds_dir)
