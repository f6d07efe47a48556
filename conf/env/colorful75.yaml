# Dataset 4's task: as 3 with per-episode colours, common start pose.
name: colorful75
scene: colorful75
max_steps: 250         # episode length = the dataset's sequence length (time limit)
state_dim: 3         # dimension of the ground truth
image_size: 64        # rendered frame (obs=learned uses the run's image size)
success: end          # end: the last frame is a goal frame | any: some frame is
actions: native        # native: the scene's own action set | discrete: dataset 2's 26 moves on a continuous arm scene (srl/rl/actions.py)
