# The frame itself, end to end with stable-baselines3's CNN policy (NatureCNN).
name: pixels
policy: CnnPolicy
