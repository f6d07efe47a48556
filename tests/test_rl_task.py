"""The RL task wrapper and observations on the real scenes (in process, fast): time limit, success flags,
ground-truth and encoder observations, the encoders of run folders."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from sim.scenes import make_env as make_scene
from srl.rl.encoders import fuse_conv_bn, random_encoder
from srl.rl.envs import make_env
from srl.rl.task import SceneTask


def _toward_button(env, state):
    """The discrete action whose vector points most directly at the press point (the hand's goal)."""
    goal = np.array(env.unwrapped.reference_points["button"]["point"])
    steps = np.clip(np.round((goal - state) / 0.05), -1, 1)
    if not steps.any():
        steps = np.array([0.0, 0.0, -1.0])  # at the goal: press down, the hand stays
    return int(np.argmin(np.abs(env.unwrapped.action_table / 0.05 - steps).sum(axis=1)))


def test_reaching_the_button_is_a_success_and_the_episode_is_truncated_at_max_steps():
    env = make_env({"scene": "static_button_distractors", "image_size": 64, "max_steps": 14,
                    "success": "end", "obs": "ground_truth", "state_dim": 3})
    obs, info = env.reset(seed=101)
    assert obs.shape == (3,) and np.allclose(obs, info["state"])
    rewards, truncated, t = [], False, 0
    while not truncated:
        obs, r, terminated, truncated, info = env.step(_toward_button(env, obs))
        rewards.append(r)
        t += 1
        assert not terminated
        assert ("is_success" in info) == truncated
    assert t == 14
    assert rewards[-1] == 1.0 and info["is_success"] and info["touched_end"] and info["touched_any"]
    env.close()


@pytest.mark.parametrize("scene, kwargs", [("complex_3d", {"second_arm_spread": 0.5}), ("mobile_robot", {})])
def test_ground_truth_observation_renders_nothing_and_changes_nothing(scene, kwargs, monkeypatch):
    """The ground-truth obs turns the scene's rendering off: no getCameraImage call, and the same states, rewards
    and extras, step for step, as a rendering scene with the same seed and actions."""
    import pybullet

    rendering = make_scene(scene, image_size=64, **kwargs)
    gt = make_env({"scene": scene, "image_size": 64, "max_steps": 30, "success": "end", "obs": "ground_truth",
                   "state_dim": rendering.state_dim, "scene_kwargs": kwargs})
    assert gt.unwrapped.render_frames is False and rendering.render_frames is True
    calls = []
    real = pybullet.getCameraImage
    monkeypatch.setattr(pybullet, "getCameraImage",
                        lambda *a, **k: calls.append(k.get("physicsClientId")) or real(*a, **k))
    frame, want = rendering.reset(seed=7)
    assert calls == [rendering.client] and frame.any()
    obs, got = gt.reset(seed=7)
    rng = np.random.default_rng(0)
    for _ in range(30):
        assert np.array_equal(obs, want["state"]) and got["reward"] == want["reward"]
        for key, value in want["extras"].items():
            assert np.array_equal(got["extras"][key], value), key
        a = (rng.uniform(-0.05, 0.05, 3).astype(np.float32) if rendering.action_kind == "continuous"
             else int(rng.integers(rendering.action_space.n)))
        _, _, _, _, want = rendering.step(a)
        obs, _, _, _, got = gt.step(a)
    assert gt.unwrapped.client not in calls and len(calls) == 31  # only the rendering scene rendered
    assert gt.unwrapped.render_frame().any() and calls[-1] == gt.unwrapped.client  # render_frame still renders
    rendering.close()
    gt.close()


def test_moving_away_is_no_success_and_success_any_counts_one_touch():
    env = SceneTask(make_scene("static_button_distractors", image_size=64), "static_button_distractors", 14, "any")
    _, info = env.reset(seed=101)
    for _ in range(12):
        _, _, _, _, info = env.step(_toward_button(env, info["state"]))
    up = int(np.argmin(np.abs(env.unwrapped.action_table - [0, 0, 0.05]).sum(axis=1)))
    for _ in range(2):
        _, r, _, truncated, info = env.step(up)
    assert truncated and r != 1.0
    assert info["touched_any"] and not info["touched_end"] and info["is_success"]  # success: any
    env.close()


def test_mobile_robot_corner_task():
    env = SceneTask(make_scene("mobile_robot", image_size=64), "mobile_robot", 5, "end")
    env.reset(seed=100, options={"start": [-0.3, 0.3]})
    up_left = 3 + 8  # direction 135 deg, the long step
    for _ in range(5):
        _, r, _, truncated, info = env.step(up_left)
    assert truncated and r == 10.0 and info["is_success"]
    env.close()


def test_unknown_success_mode_and_scene_are_refused():
    scene = make_scene("mobile_robot", image_size=64)
    with pytest.raises(ValueError, match="env.success"):
        SceneTask(scene, "mobile_robot", 5, "sometimes")
    with pytest.raises(ValueError, match="env.scene"):
        SceneTask(scene, "nowhere", 5)
    scene.close()


def test_encoder_observation_is_the_encoders_state_of_the_frame():
    spec = {"scene": "static_button_distractors", "image_size": 64, "max_steps": 5, "obs": "random",
            "state_dim": 3, "random": {"backbone": "cnn", "state_dim": 4, "seed": 7}}
    env = make_env(spec)
    obs, _ = env.reset(seed=100)
    assert obs.shape == (4,) and obs.dtype == np.float32
    frame = env.unwrapped.render_frame()
    with torch.no_grad():
        want = random_encoder("cnn", 4, 64, seed=7).encode(torch.from_numpy(frame)[None])[0].numpy()
    assert np.allclose(obs, want, atol=1e-5)
    env.close()


@pytest.mark.parametrize("backbone, kwargs, size, folded", [
    ("cnn", {}, 64, 5),
    # stem, the 16 blocks' 2 or 3, head: 49; the ImageNet weights, whose "SAME"-padding convolutions keep their class
    ("efficientnet_lite0", {"freeze": 18, "pretrained": True, "normalize": "imagenet"}, 128, 49),
])
def test_fusing_batchnorm_keeps_the_function(backbone, kwargs, size, folded):
    from srl.methods.encoder import EncoderModule

    torch.manual_seed(0)
    m = EncoderModule(backbone=backbone, state_dim=3, **kwargs).eval()
    if backbone == "cnn":  # non-trivial statistics (the ImageNet encoder has its own)
        for bn in [x for x in m.modules() if isinstance(x, torch.nn.BatchNorm2d)]:
            bn.running_mean.uniform_(-1, 1), bn.running_var.uniform_(0.5, 2), bn.weight.data.uniform_(0.5, 2)
    convs = [x for x in m.modules() if isinstance(x, torch.nn.Conv2d)]
    x = torch.randint(0, 256, (2, size, size, 3), dtype=torch.uint8)
    with torch.no_grad():
        before = m.encode(x)
        assert fuse_conv_bn(m) == folded
        after = m.encode(x)
    assert not any(isinstance(x, torch.nn.BatchNorm2d) for x in m.modules())
    fused = [x for x in m.modules() if isinstance(x, torch.nn.Conv2d)]
    assert [type(c) for c in fused] == [type(c) for c in convs]  # each convolution keeps its class (its padding)
    torch.testing.assert_close(after, before, rtol=1e-4, atol=1e-4)
