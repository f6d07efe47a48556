# A random frozen encoder (the floor): the small CNN freshly initialised.
name: random
policy: MlpPolicy
backbone: cnn
state_dim: null       # null: the env's state_dim
encoder_seed: null    # null: the job's seed
