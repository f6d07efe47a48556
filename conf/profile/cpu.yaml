# @package _global_
# CPU profile: 64 px images, small CNN, batches of 64 transitions, lr 1e-3 (the measurements: docs/benchmarks.md).
image_size: 64
batch_size: 64
lr: 1e-3
lr_decay: 0.0
epochs: 15
# the paper's "3 frozen layers" (ResNet stem conv1+bn1+relu) is the CNN's first conv block here
partial_freeze: 1
