"""stable-baselines3 callbacks of the RL job: a tqdm progress bar (SB3's own needs ``rich``, not installed) and
the evaluation curve (the fixed evaluation every ``every`` steps: success rate against budget from one run)."""

from __future__ import annotations

import time

from stable_baselines3.common.callbacks import BaseCallback
from tqdm.auto import tqdm


class ProgressBar(BaseCallback):
    def _on_training_start(self) -> None:

        total = self.locals["total_timesteps"] - self.model.num_timesteps
        self.bar = tqdm(total=total, unit="step", desc="PPO", dynamic_ncols=True, mininterval=2.0)

    def _on_step(self) -> bool:
        self.bar.update(self.training_env.num_envs)
        return True

    def _on_training_end(self) -> None:
        self.bar.close()


class EvalCurve(BaseCallback):
    """Runs ``evaluate(model)`` (a dict with ``success_rate``, ``mean_return``, ``touched_any_rate``) each time
    another ``every`` environment steps have been collected *and trained on* (at the start of the next rollout,
    after PPO's update) and at the end of training; the points are in ``self.points`` and in the SB3 log
    (``eval/*``), the last full evaluation in ``self.last`` (``(steps, result)``)."""

    def __init__(self, evaluate, every: int):
        super().__init__()
        self.evaluate, self.every, self.points, self._next = evaluate, int(every), [], int(every)
        self.wall = 0.0  # seconds spent evaluating (not training)
        self.last = None

    def _point(self) -> None:
        t = time.time()
        ev = self.evaluate(self.model)
        self.wall += time.time() - t
        self.last = (int(self.num_timesteps), ev)
        point = {"steps": int(self.num_timesteps), "success_rate": ev["success_rate"],
                 "mean_return": ev["mean_return"], "touched_any_rate": ev["touched_any_rate"]}
        self.points.append(point)
        for k in ("success_rate", "mean_return"):
            self.logger.record(f"eval/{k}", point[k])

    def _on_rollout_start(self) -> None:
        if self.every > 0 and self.num_timesteps >= self._next:
            while self._next <= self.num_timesteps:
                self._next += self.every
            self._point()

    def _on_step(self) -> bool:
        return True

    def _on_training_end(self) -> None:
        if self.every > 0 and (not self.points or self.points[-1]["steps"] != self.num_timesteps):
            self._point()
