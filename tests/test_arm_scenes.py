"""The button-reaching arm scenes (datasets 2-4) on real PyBullet: contract, distractors, rewards, determinism."""

from __future__ import annotations

import numpy as np
import pytest

from sim.scenes import arm

VARIANTS = arm.VARIANTS


@pytest.fixture(scope="module")
def envs():
    made = {v: arm.make_env(variant=v, image_size=64) for v in VARIANTS}
    yield made
    for env in made.values():
        env.close()


def rollout(env, seed, steps, policy_seed=None):
    obs, info = env.reset(seed=seed)
    policy = arm.make_policy(env, np.random.default_rng(seed if policy_seed is None else policy_seed))
    frames, infos, actions, rewards = [obs], [info], [], [info["reward"]]
    for _ in range(steps):
        action = policy.act(obs, info)
        obs, reward, terminated, truncated, info = env.step(action)
        assert not terminated and not truncated
        frames.append(obs)
        infos.append(info)
        actions.append(action)
        rewards.append(reward)
    return np.stack(frames), infos, actions, np.array(rewards)


@pytest.mark.parametrize("variant", VARIANTS)
def test_contract(envs, variant):
    env = envs[variant]
    obs, info = env.reset(seed=0)
    assert obs.shape == (64, 64, 3) and obs.dtype == np.uint8
    assert env.observation_space.contains(obs)
    assert info["state"].shape == (3,) and info["state"].dtype == np.float32
    assert info["reward"] in (-1.0, 0.0, 1.0)
    ex = info["extras"]
    shapes = {"button_pos": (3,), "distractor_pos": (3, 3), "lever_angle": (1,), "colors": (8, 3),
              "second_arm_joints": (7,)}
    assert {k: v.shape for k, v in ex.items()} == shapes
    assert all(v.dtype == np.float32 for v in ex.values())
    assert env.state_dim == 3 and env.action_dim == 3 and len(env.state_names) == 3
    assert set(env.reward_meaning) == {"-1", "0", "1"}
    assert set(env.reference_points) == {"button", "start"}
    assert {"view_matrix", "projection_matrix", "width", "height"} <= set(env.camera)
    assert env.render_frame().shape == (64, 64, 3)
    policy = arm.make_policy(env, np.random.default_rng(0))
    action = policy.act(obs, info)
    obs2, reward, *_ = env.step(action)
    assert obs2.shape == obs.shape and reward in (-1.0, 0.0, 1.0)
    vec = env.action_vector(action)
    assert vec.shape == (3,) and vec.dtype == np.float32
    if variant == "static_button_distractors":
        assert env.action_kind == "discrete" and env.action_table.shape == (26, 3)
        assert np.allclose(env.action_table, arm.ArmButtonEnv.ACTIONS)
        assert np.allclose(np.unique(arm.ACTIONS), [-0.05, 0.0, 0.05])
        assert not np.any(np.all(arm.ACTIONS == 0, axis=1))
        assert len({tuple(a) for a in arm.ACTIONS}) == 26
        assert env.action_index(action) == int(action)
        assert np.array_equal(vec, arm.ACTIONS[int(action)])
    else:
        assert env.action_kind == "continuous" and env.action_table is None
        assert env.action_index(action) == -1
        assert np.all(np.abs(vec) <= 0.068 + 1e-7)
        assert np.any(ex["second_arm_joints"] != 0)
    if variant == "static_button_distractors":
        assert np.all(ex["second_arm_joints"] == 0)


def test_distractors_move_within_a_sequence(envs):
    _, infos, _, _ = rollout(envs["static_button_distractors"], seed=1, steps=6)
    cubes = np.stack([i["extras"]["distractor_pos"][:2] for i in infos])
    lever = np.array([i["extras"]["lever_angle"][0] for i in infos])
    assert np.all(np.linalg.norm(cubes[-1] - cubes[0], axis=1) > 1e-3)
    assert np.ptp(lever) > 1e-3
    button = np.stack([i["extras"]["button_pos"] for i in infos])
    assert np.ptp(button, axis=0).max() == 0  # the button is static


def test_second_arm_static_within_and_posed_anew_between_sequences(envs):
    env = envs["complex_3d"]
    poses = []
    for seed in (0, 1):
        frames, infos, _, _ = rollout(env, seed=seed, steps=4)
        joints = np.stack([i["extras"]["second_arm_joints"] for i in infos])
        assert np.ptp(joints, axis=0).max() == 0
        live = np.array([arm.p.getJointState(env.second_arm, j, physicsClientId=env.client)[0] for j in range(7)])
        assert np.allclose(live, joints[0], atol=1e-6)
        poses.append(joints[0])
    assert np.abs(poses[0] - poses[1]).max() > 0.1


def test_colorful_colours_and_common_start(envs):
    env = envs["colorful75"]
    colours, starts, first_frames = [], [], []
    for seed in (0, 1, 2):
        frames, infos, _, _ = rollout(env, seed=seed, steps=3)
        c = np.stack([i["extras"]["colors"] for i in infos])
        assert np.ptp(c, axis=0).max() == 0  # constant within a sequence
        colours.append(c[0])
        starts.append(infos[0]["state"])
        first_frames.append(frames[0].astype(int))
    for a, b in [(0, 1), (0, 2), (1, 2)]:
        assert np.all(np.abs(colours[a] - colours[b]).max(axis=1) > 0.01)  # every object changes colour
        assert np.abs(first_frames[a] - first_frames[b]).mean() > 10  # ... and the image shows it
    for s in starts:
        assert np.allclose(s, arm.START, atol=2e-3)
    assert np.allclose(env.reference_points["start"]["point"], arm.START)
    other = envs["static_button_distractors"]
    assert np.array_equal(other.reset(seed=0)[1]["extras"]["colors"], other.reset(seed=5)[1]["extras"]["colors"])


@pytest.mark.parametrize("variant", ["static_button_distractors", "complex_3d"])
def test_ground_truth_follows_the_action(envs, variant):
    env = envs[variant]
    _, info = env.reset(seed=3)
    rng = np.random.default_rng(0)
    inside = (arm.HARD_LO + 1e-3, arm.HARD_HI - 1e-3)
    for _ in range(12):
        while True:  # an action whose target stays inside the hard limits
            if env.action_kind == "discrete":
                action = int(rng.integers(0, 26))
            else:
                action = rng.uniform(-0.068, 0.068, 3).astype(np.float32)
            target = info["state"].astype(np.float64) + env.action_vector(action)
            if np.all(target > inside[0]) and np.all(target < inside[1]):
                break
        _, _, _, _, info = env.step(action)
        assert np.abs(info["state"] - target).max() < 2e-3
    # at the hard limit the target is clipped: pushing down on the floor leaves the hand at Z_PRESS
    if env.action_kind == "discrete":
        down = int(np.argmin(np.abs(arm.ACTIONS - [0, 0, -0.05]).sum(axis=1)))
    else:
        down = np.array([0, 0, -0.068], np.float32)
    assert np.allclose(env.action_vector(down)[:2], 0) and env.action_vector(down)[2] < 0
    for _ in range(8):
        before = info["state"].copy()
        _, _, _, _, info = env.step(down)
    assert abs(info["state"][2] - arm.Z_PRESS) < 2e-3
    assert np.abs(info["state"] - before).max() < 2e-3


def test_reward_rules(envs):
    env = envs["static_button_distractors"]
    press = np.array(env.reference_points["button"]["point"])
    centre = (arm.WORK_LO + arm.WORK_HI) / 2
    assert env.reward_of(press) == 1.0
    assert env.reward_of(press + [0.0, 0.0, 0.1]) == 0.0
    assert env.reward_of(centre) == 0.0
    assert env.reward_of(np.array([arm.WORK_HI[0] + 0.03, centre[1], centre[2]])) == -1.0  # out of workspace
    # field of view: the camera target projects to the image centre, points behind the camera are out
    assert np.allclose(env.project(arm.CAM_TARGET), [32, 32], atol=0.5)
    assert env.in_view(arm.CAM_TARGET)
    eye, target = np.array(arm.CAM_EYE), np.array(arm.CAM_TARGET)
    assert not env.in_view(eye + (eye - target))
    assert not env.in_view(target + np.array([0.0, 2.0, 0.0]))  # far to one side
    # the projection agrees with the renderer: the button centre lands on a red pixel
    obs, _ = env.reset(seed=0)
    col, row = env.project(env.button_pos).astype(int)
    r, g, b = obs[row, col].astype(int)
    assert r > 120 and r > 2 * g and r > 2 * b


def test_all_rewards_occur_on_a_small_dataset(envs):
    env = envs["static_button_distractors"]
    rewards = np.concatenate([rollout(env, seed=s, steps=59)[3] for s in range(10)])  # 10 x 60 frames
    assert rewards.shape == (600,)
    assert {v: int((rewards == v).sum()) > 0 for v in (-1.0, 0.0, 1.0)} == {-1.0: True, 0.0: True, 1.0: True}


@pytest.mark.parametrize("variant", ["static_button_distractors", "colorful75"])
def test_determinism(envs, variant):
    used = envs[variant]
    rollout(used, seed=11, steps=3)  # leave the shared env in some other state first
    fresh = arm.make_env(variant=variant, image_size=64)
    try:
        a = rollout(fresh, seed=7, steps=8, policy_seed=5)
        b = rollout(used, seed=7, steps=8, policy_seed=5)
    finally:
        fresh.close()
    assert np.array_equal(a[0], b[0])
    assert np.array_equal(a[3], b[3])
    for ia, ib in zip(a[1], b[1], strict=True):
        assert np.array_equal(ia["state"], ib["state"])
        for k in ia["extras"]:
            assert np.array_equal(ia["extras"][k], ib["extras"][k]), k
    c = rollout(used, seed=8, steps=8, policy_seed=5)
    assert not np.array_equal(a[0], c[0])


def test_make_env_rejects_unknown_arguments():
    with pytest.raises(ValueError):
        arm.make_env(variant="nope")
    with pytest.raises(TypeError):
        arm.make_env(variant="complex_3d", imagesize=32)


def test_distractor_step_sets_the_random_walk_speed():
    """distractor_step is the per-axis std (m) of the cubes' and lever base's per-frame walk; 0 keeps them still."""
    moves = {}
    for step in (0.0, 0.02, 0.08):
        env = arm.make_env(variant="static_button_distractors", image_size=16, distractor_step=step, lever_step=0.0)
        try:
            _, infos, _, _ = rollout(env, seed=3, steps=30)
        finally:
            env.close()
        pos = np.stack([i["extras"]["distractor_pos"][:, :2] for i in infos])  # (T, 3 objects, xy)
        lever = np.array([i["extras"]["lever_angle"][0] for i in infos])
        assert np.ptp(lever) == 0.0  # lever_step=0: the lever angle stays put
        moves[step] = float(np.linalg.norm(np.diff(pos, axis=0), axis=-1).mean())
    assert moves[0.0] == 0.0
    assert 0.5 * 0.02 < moves[0.02] < moves[0.08]
    with pytest.raises(ValueError, match="distractor_step"):
        arm.make_env(variant="complex_3d", distractor_step=-0.1)


def _smoothness(x: np.ndarray, episode: np.ndarray) -> float:
    """E‖x_{t+1} − x_t‖² / (2 Var x): 1 for independent draws, → 0 for a feature that barely moves."""
    x = x.reshape(len(x), -1)
    same = episode[1:] == episode[:-1]
    d = (x[1:] - x[:-1])[same]
    return float((d ** 2).sum(1).mean() / (2 * x.var(0).sum()))


def test_distractors_move_more_randomly_than_the_hand():
    """Dataset 2's premise: relative to their spread, the distractors change more per frame than the hand does,
    so the temporal-coherence prior finds them costlier to encode than the hand (see the module docstring)."""
    env = arm.make_env(variant="static_button_distractors", image_size=16)
    hands, objs, angle, episode = [], [], [], []
    try:
        for ep in range(4):
            _, infos, _, _ = rollout(env, seed=100 + ep, steps=90)
            hands += [i["state"] for i in infos]
            objs += [i["extras"]["distractor_pos"][:, :2] for i in infos]
            angle += [i["extras"]["lever_angle"] for i in infos]
            episode += [ep] * len(infos)
    finally:
        env.close()
    episode = np.array(episode)
    objs = np.stack(objs)
    hand = _smoothness(np.stack(hands), episode)
    for k in range(3):  # cube 1, cube 2, lever base
        assert _smoothness(objs[:, k], episode) > 1.3 * hand
    assert _smoothness(np.stack(angle), episode) > 1.3 * hand
