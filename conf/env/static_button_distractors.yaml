# Dataset 2's task: reach and touch the button (reward 1 touching, -1 out of view/workspace); 26 actions.
name: static_button_distractors
scene: static_button_distractors
max_steps: 90         # episode length = the dataset's sequence length (time limit)
state_dim: 3         # dimension of the ground truth
image_size: 64        # rendered frame (obs=learned uses the run's image size)
success: end          # end: the last frame is a goal frame | any: some frame is
actions: native        # native: the scene's own action set | discrete: dataset 2's 26 moves on a continuous arm scene (srl/rl/actions.py)
