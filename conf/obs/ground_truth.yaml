# The true state (hand xyz / robot xy): the ceiling.
name: ground_truth
policy: MlpPolicy
