# @package _global_
# Table 1, the paper's "random" reference location (§III-A: "choose its location either 1) randomly (where the
# problem of some sequences not containing this point may arise), or 2) ad-hoc"; §V: the fifth prior improves
# "no matter the choice of location of the reference point (including choosing random points)"). The paper's
# table 1 gives no number for it. Five priors, the reference point a random training state (drawn per seed,
# priors/five_random.yaml) with the dataset's tolerance; partial freeze as priors5_freeze3.
defaults:
  - override /method: priors
  - override /priors: five_random
backbone:
  freeze: ${partial_freeze}
column: priors5_ref_random
