# torchvision ResNet18 -> FC 512 -> ReLU -> FC state_dim. freeze = number of ResNet children frozen
# (conv1, bn1, relu, maxpool, layer1, layer2, layer3, layer4: 0..8); frozen BatchNorm stays in eval mode.
name: resnet18
freeze: 3
pretrained: false      # true: ImageNet weights from torchvision (needs the file or a network); or a local .pth path
hidden: 512
normalize: imagenet    # input normalisation: imagenet (per-channel mean/std) | simple (x/255 - 0.5)
# Speed settings (docs/benchmarks.md, bench/bench_loop.py): auto = bf16-mixed where bf16 is native (CUDA, or a CPU
# with AMX / AVX512-BF16), else 32-true; the paper profile sets bf16-mixed.
precision: auto
channels_last: true
# frozen-prefix cache (srl/backbones/feature_cache.py): with freeze >= 6 (through layer2) "auto" computes the frozen layers'
# output once per frame and trains the rest from it (same results); on | off force it.
frozen_cache: auto
frozen_cache_mb: 1024  # memory budget; over it, training runs through the frozen layers (a message says so)
frozen_cache_dir: null   # a folder: the frozen-prefix cache is stored there and shared by jobs with the same frozen weights and frames
