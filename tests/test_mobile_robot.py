"""Dataset 1 scene (real PyBullet): kinematics, rewards, camera, default dataset statistics."""

from __future__ import annotations

import numpy as np
import pytest

from sim.scenes import make_env, make_policy
from sim.scenes.mobile_robot import ACTIONS, LIMIT


@pytest.fixture(scope="module")
def env():
    e = make_env("mobile_robot", image_size=64)
    yield e
    e.close()


def test_contract_attributes(env):
    assert env.state_dim == 2 and env.state_names == ["x", "y"]
    assert env.action_kind == "discrete" and env.action_dim == 2
    assert env.action_table.shape == (16, 2) and env.action_space.n == 16
    assert len({tuple(np.round(a, 6)) for a in env.action_table}) == 16
    np.testing.assert_allclose(sorted(set(np.round(np.linalg.norm(ACTIONS, axis=1), 6))), [0.1, 0.2])
    assert set(env.reward_meaning) == {"10.0", "-1.0", "0.0"}
    assert set(env.camera) >= {"view_matrix", "projection_matrix", "width", "height"}
    assert env.reference_points["corner"] == {"point": [-0.7, 0.7], "tolerance": [0.2, 0.2]}


def test_state_moves_by_action_vector(env):
    for k in range(16):
        obs0, info0 = env.reset(seed=0, options={"start": [0.0, 0.0]})
        obs, r, terminated, truncated, info = env.step(k)
        np.testing.assert_allclose(info["state"] - info0["state"], env.action_vector(k), atol=1e-6)
        assert r == info["reward"] == 0.0 and not terminated and not truncated
        assert env.action_index(k) == k
        assert obs.dtype == np.uint8 and obs.shape == (64, 64, 3)
        assert not np.array_equal(obs, obs0)  # the robot is visible and moved


def test_wall_touch_gives_minus_one(env):
    _, info = env.reset(seed=0, options={"start": [LIMIT - 0.05, 0.0]})
    assert info["reward"] == 0.0
    _, r, _, _, info = env.step(0)  # +x by 0.1: bumps into the right (blue) wall and stays inside
    assert r == -1.0
    np.testing.assert_allclose(info["state"], [LIMIT, 0.0], atol=1e-6)
    assert info["extras"]["wall_contact"].tolist() == [0, 0, 1, 0]
    _, r, _, _, info = env.step(2)  # sliding along the wall still touches it
    assert r == -1.0
    _, r, _, _, info = env.step(4)  # moving away: no contact
    assert r == 0.0 and not info["extras"]["wall_contact"].any()


def test_corner_gives_plus_ten(env):
    _, info = env.reset(seed=0, options={"start": [-0.45, 0.45]})
    assert info["reward"] == 0.0
    _, r, _, _, info = env.step(3)  # up-left by 0.1: enters the region x <= -0.5, y >= 0.5
    assert r == 10.0
    for _ in range(5):
        _, r, _, _, info = env.step(11)  # up-left by 0.2 until pressed into the corner: still +10
        assert r == 10.0
    np.testing.assert_allclose(info["state"], [-LIMIT, LIMIT], atol=1e-6)
    ref = env.reference_points["corner"]
    assert (np.abs(info["state"] - ref["point"]) <= np.array(ref["tolerance"]) + 1e-6).all()


def test_walls_have_their_colours_at_64px(env):
    obs, _ = env.reset(seed=0, options={"start": [0.0, 0.0]})
    obs = obs.astype(int)
    mid = 32
    left, right = obs[mid, 3], obs[mid, 60]  # the walls are ~4 px wide, 2 px from the image border
    top, bottom = obs[3, mid], obs[60, mid]
    assert left[0] > 150 and left[1] > 150 and left[2] < 80, left  # yellow
    assert top[0] > 150 and top[1] < 80 and top[2] < 80, top  # red
    assert right[2] > 150 and right[0] < 80, right  # blue
    assert bottom[1] > 120 and bottom[0] < 80 and bottom[2] < 80, bottom  # green


def test_reset_is_seeded(env):
    starts = [env.reset(seed=s)[1]["state"] for s in (1, 2, 1)]
    np.testing.assert_array_equal(starts[0], starts[2])
    assert not np.array_equal(starts[0], starts[1])


def test_policy_persistence(env):
    _, info = env.reset(seed=0, options={"start": [0.0, 0.0]})
    policy = make_policy("mobile_robot", env, np.random.default_rng(0))
    acts = [policy.act(None, info) for _ in range(200)]
    repeats = np.mean(np.diff(acts) == 0)
    assert 0.6 < repeats < 0.95 and len(set(acts)) == 16


def test_default_dataset_has_all_rewards(tmp_path):
    from sim.dataset_reader import load_dataset
    from sim.record import generate_dataset

    out = generate_dataset("mobile_robot", tmp_path / "mobile_robot-64px", episodes=11, steps=99, image_size=64,
                           seed=0, workers=1, quiet=True)
    ds = load_dataset(out)
    reward, episode = ds.arrays["reward"], ds.arrays["episode"]
    values, counts = np.unique(reward, return_counts=True)
    counts = dict(zip(values.tolist(), counts.tolist(), strict=True))
    assert counts.get(10.0, 0) > 10 and counts.get(-1.0, 0) > 10 and counts.get(0.0, 0) > 300, counts
    assert len(np.unique(episode[reward == 10.0])) >= 3  # several sequences reach the corner
    assert np.abs(ds.arrays["state"]).max() <= LIMIT + 1e-6
