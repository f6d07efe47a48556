# Dataset 3's task: as 2 with the static second arm; continuous actions.
name: complex_3d
scene: complex_3d
max_steps: 200         # episode length = the dataset's sequence length (time limit)
state_dim: 3         # dimension of the ground truth
image_size: 64        # rendered frame (obs=learned uses the run's image size)
success: end          # end: the last frame is a goal frame | any: some frame is
actions: native        # native: the scene's own action set | discrete: dataset 2's 26 moves on a continuous arm scene (srl/rl/actions.py)
