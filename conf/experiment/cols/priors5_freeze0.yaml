# @package _global_
# Column "5Priors 0f": five priors (dataset's default reference), the whole encoder fine-tuned.
defaults:
  - override /method: priors
  - override /priors: five
backbone:
  freeze: ${finetune_freeze}  # 0 (everything trains) but in profile=pretrained
column: priors5_freeze0
