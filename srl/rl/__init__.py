"""The RL room: PPO (stable-baselines3) on a frozen representation, on the datasets' own tasks. It builds on
:mod:`srl.run` (run folders, builders) and :mod:`srl.methods`; nothing outside it imports it.

- :mod:`srl.rl.task`: the scene as an RL task (episode length, start distribution, success);
- :mod:`srl.rl.observations`: what the policy sees (ground truth, a frozen encoder's state, pixels);
- :mod:`srl.rl.encoders`: the frozen encoders (a run folder's, a random one);
- :mod:`srl.rl.envs`: the vectorised environment the job trains on;
- :mod:`srl.rl.vec_encode`: the frozen encoder on the whole vector's frames in the main process (``encode=main``);
- :mod:`srl.rl.rollouts`: the fixed evaluation episodes;
- :mod:`srl.rl.sb3_callbacks`: the evaluation curve and progress bar of a PPO run;
- :mod:`srl.rl.job`: one RL job (``run(cfg)``), writing ``rl.json``;
- :mod:`srl.rl.cli`: the ``srl-rl`` entry point (Hydra; nothing imports it);
- :mod:`srl.rl.throughput`: steps/s with the encoder in the loop vs bare rendering (entry point).
"""
