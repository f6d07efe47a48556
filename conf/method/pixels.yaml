# No training: the raw image, block-averaged to `resolution` px per side, is the state (resolution² × 3
# values in [0, 1]; state_dim is not used).  16 px keeps the exact kNN of the metrics tractable on every
# dataset (64 px = 12 288 values: hours on table 4) while the robot still changes the pixels it covers.
# See srl/methods/fixed.py.
name: pixels
resolution: 16
