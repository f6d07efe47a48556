# Small 5-block CNN for CPU work (~1000 img/s at 64 px on 2 cores). freeze counts its conv blocks (0..5).
name: cnn
freeze: 0
pretrained: false
hidden: 512
normalize: simple
pool_size: 2           # the last feature maps are average-pooled to pool_size x pool_size, then flattened
# Speed settings (docs/benchmarks.md, bench/bench_loop.py): channels_last fp32 is the fastest correct mode of this
# CNN on CPU (bf16 autocast is slower); the top-level precision / channels_last keys default to these.
precision: 32-true
channels_last: true
frozen_cache: auto     # frozen-prefix cache (srl/feature_cache.py): auto (never for the CNN: its prefix is cheap) | on | off
frozen_cache_mb: 1024  # memory budget of that cache; over it, training runs through the frozen blocks (a message says so)
