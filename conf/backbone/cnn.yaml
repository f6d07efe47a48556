# Small 5-block CNN for CPU work (its speed: docs/benchmarks.md). freeze counts its conv blocks (0..5).
name: cnn
freeze: 0
pretrained: false
hidden: 512
normalize: simple
pool_size: 2           # the last feature maps are average-pooled to pool_size x pool_size, then flattened
# Speed settings (docs/benchmarks.md, bench/bench_loop.py); the top-level precision / channels_last keys default to
# these. auto = bf16-mixed where bf16 is native (CUDA, or a CPU with AMX / AVX512-BF16; docs/benchmarks.md), else
# 32-true (srl.run.build.resolve_precision).
precision: auto
channels_last: true
frozen_cache: auto     # frozen-prefix cache (srl/backbones/feature_cache.py): auto (never for the CNN: its prefix is cheap) | on | off
frozen_cache_mb: 1024  # memory budget of that cache; over it, training runs through the frozen blocks (a message says so)
frozen_cache_dir: null   # a folder: the frozen-prefix cache is stored there and shared by jobs with the same frozen weights and frames
