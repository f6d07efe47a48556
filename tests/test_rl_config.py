"""The RL configs compose, and each env's episode length and state size are its dataset's."""

from __future__ import annotations

from pathlib import Path

import pytest
from hydra_utils import compose_train, group_options
from omegaconf import OmegaConf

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
