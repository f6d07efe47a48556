# Dataset 1's task: reach the top-left corner (reward 10 there, -1 touching a wall); 16 actions.
name: mobile_robot
scene: mobile_robot
max_steps: 99         # episode length = the dataset's sequence length (time limit)
state_dim: 2         # dimension of the ground truth
image_size: 64        # rendered frame (obs=learned uses the run's image size)
success: end          # end: the last frame is a goal frame | any: some frame is
actions: native        # native: the scene's own action set | discrete: dataset 2's 26 moves on a continuous arm scene (srl/rl/actions.py)
