"""The RL configs compose, and each env's episode length and state size are its dataset's."""

from __future__ import annotations

from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from hydra_utils import compose_train, group_options
from omegaconf import OmegaConf

from sim.scenes import make_env as make_scene
from srl.rl.envs import make_env
from srl.rl.job import RLConfigError, build_spec
from srl.rl.observations import OBSERVATIONS as OBS_TYPES
from srl.rl.task import GOAL_REWARD


@pytest.mark.parametrize("env", group_options("env"))
def test_env_is_the_datasets_task(env):
    cfg = compose_train([f"env={env}"], name="rl")
    dataset = OmegaConf.load(Path(__file__).resolve().parent.parent / "conf" / "dataset" / f"{env}.yaml")
    assert cfg.env.scene == dataset.scene and cfg.env.scene in GOAL_REWARD
    assert cfg.env.max_steps == dataset.steps and cfg.env.state_dim == dataset.state_dim


@pytest.mark.parametrize("obs", group_options("obs"))
def test_obs_options_are_the_known_types(obs):
    cfg = compose_train([f"obs={obs}", "run=null"], name="rl")
    assert cfg.obs.name == obs and obs in OBS_TYPES
    if obs != "learned":
        spec, info = build_spec(cfg)
        assert spec["obs"] == obs and info is None


def test_bad_values_name_their_key(tmp_path):
    for overrides, key in [(["total_steps=0"], "total_steps"), (["n_envs=0"], "n_envs"), (["encode=gpu"], "encode"),
                           ([f"run={tmp_path}"], "run"), (["obs=learned"], "run")]:
        with pytest.raises(RLConfigError, match=f"^{key}"):
            build_spec(compose_train(overrides, name="rl"))


def test_scene_options_reach_the_env_and_a_bad_one_names_its_key():
    """A severity knob (issue 37) is an env option: +env.scene_kwargs.<key>=<value> builds that scene."""
    spec, _ = build_spec(compose_train(["env=complex_3d", "+env.scene_kwargs.second_arm=false"], name="rl"))
    assert spec["scene_kwargs"] == {"second_arm": False}
    env = make_env(spec)
    try:
        assert env.unwrapped.has_second_arm is False and env.unwrapped.variant == "complex_3d"
    finally:
        env.close()
    assert build_spec(compose_train(["env=complex_3d"], name="rl"))[0]["scene_kwargs"] == {}
    with pytest.raises(RLConfigError, match=r"^env.scene_kwargs: randomization: colorful75 is randomised already"):
        build_spec(compose_train(["env=colorful75", "+env.scene_kwargs.randomization=0.5"], name="rl"))


def test_the_discrete_action_set_drives_a_continuous_scene_by_dataset_2s_moves():
    """env.actions=discrete (issue 37's fallback): action i is the row i of the scene's own move table, so a step
    through the wrapper is the same step as the scene's with that vector; a discrete scene or a bad name is refused
    in one line naming the key."""
    spec, _ = build_spec(compose_train(["env=complex_3d", "env.actions=discrete"], name="rl"))
    assert spec["actions"] == "discrete"
    env, twin = make_env(spec), make_scene("complex_3d", image_size=64)
    try:
        assert env.action_space == gym.spaces.Discrete(26)
        table = twin.ACTIONS
        assert table.shape == (26, 3) and np.abs(table).max() == pytest.approx(0.05)
        env.reset(seed=7)
        twin.reset(seed=7)
        for i in (0, 13, 25, 4):
            _, _, _, _, info = env.step(i)
            _, _, _, _, want = twin.step(table[i].astype(np.float32))
            np.testing.assert_allclose(info["state"], want["state"], atol=1e-9)
    finally:
        env.close()
        twin.close()
    assert build_spec(compose_train(["env=complex_3d"], name="rl"))[0]["actions"] == "native"
    with pytest.raises(RLConfigError, match=r"^env.actions: discrete is for a continuous arm scene"):
        build_spec(compose_train(["env=static_button_distractors", "env.actions=discrete"], name="rl"))
    with pytest.raises(RLConfigError, match=r"^env.actions: expected one of native, discrete"):
        build_spec(compose_train(["env=complex_3d", "env.actions=joystick"], name="rl"))
