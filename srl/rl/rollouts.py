"""The fixed evaluation of a trained policy: ``episodes`` episodes started from the seeds ``seed, seed + 1, ...``
(the same for every run, so every row of a table is evaluated on the same start states), deterministic
actions, one env in this process."""

from __future__ import annotations

import numpy as np

from srl.rl.envs import make_env


def evaluate_policy(model, spec: dict, episodes: int, seed: int, normalize=None, deterministic: bool = True) -> dict:
    """Mean/std return, success rate (``is_success`` of :class:`srl.rl.task.SceneTask`), the rate of episodes
    touching the goal at least once, and the per-episode values. ``normalize``: the training ``VecNormalize``
    (its frozen observation statistics are applied), or None."""

    env = make_env(spec)
    returns, success, touched = [], [], []
    try:
        for i in range(int(episodes)):
            obs, _ = env.reset(seed=int(seed) + i)
            total, done, info = 0.0, False, {}
            while not done:
                x = normalize.normalize_obs(obs[None])[0] if normalize is not None else obs
                action, _ = model.predict(x, deterministic=deterministic)
                obs, reward, terminated, truncated, info = env.step(action)
                total += float(reward)
                done = terminated or truncated
            returns.append(total)
            success.append(bool(info.get("is_success", False)))
            touched.append(bool(info.get("touched_any", False)))
    finally:
        env.close()
    r = np.asarray(returns)
    return {"episodes": int(episodes), "seeds": [int(seed), int(seed) + int(episodes) - 1],
            "deterministic": bool(deterministic), "mean_return": float(r.mean()), "std_return": float(r.std()),
            "success_rate": float(np.mean(success)), "touched_any_rate": float(np.mean(touched)),
            "returns": [float(v) for v in r], "success": success}
