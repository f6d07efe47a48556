"""Reference-pair statistics of the priors' sampler, no training (#8 exploration): per step, the frames at the
reference point, the reference pairs, the cross-sequence ones and the sequences among the reference frames;
and the rewards of the training frames at the reference.

    python docs/results/reference_pairs.py data/complex_3d-64px button default|<tolerance> <seed>
"""

from __future__ import annotations

import sys

import numpy as np
import torch

from srl.data.datamodule import SRLDataModule
from srl.priors import pairs as P


def summary(x) -> str:
    return f"{np.mean(x):.1f} (min {np.min(x)}, max {np.max(x)})"


def main(path: str, ref: str, tol: str, seed: int, steps: int = 60) -> None:
    mobile = "mobile" in path
    match = "exact" if mobile or "static" in path else "round"  # the datasets' defaults (conf/dataset/*.yaml)
    tolerance = None if tol == "default" else [float(tol)] * (2 if mobile else 3)
    dm = SRLDataModule(path, batch_size=64, groups_per_batch=8, action_match=match, reference=ref,
                       reference_tolerance=tolerance, seed=seed)
    dm.setup("fit")
    a, at, tr = dm.arrays, dm.reference_frame_mask(), dm.train_frames
    point, tolt = torch.from_numpy(dm.reference.point), torch.from_numpy(dm.reference.tolerance)
    print(f"{path} ref={ref} point={np.round(dm.reference.point, 3).tolist()} tol={dm.reference.tolerance.tolist()}")
    seqs = np.unique(a["episode"][tr][at[tr]])
    print(f"training frames at ref: {at[tr].sum()} / {len(tr)}; training sequences containing it: "
          f"{len(seqs)} / {len(dm.train_episodes)}")
    rew = a["reward"][tr][at[tr]]
    print("their rewards:", {float(r): int((rew == r).sum()) for r in np.unique(rew)})
    n_ref, n_cross, n_seq, n_frames = [], [], [], []
    for step, b in enumerate(dm.train_dataloader()):
        if step >= steps:
            break
        pr = P.mask_to_pairs(P.reference_mask(b["frame_state"], point, tolt))
        ep = P.frame_episodes(b["idx_t"], b["idx_t1"], b["episode"], len(b["frame_state"]))
        at_b = P.at_reference(b["frame_state"], point, tolt)
        n_ref.append(len(pr))
        n_cross.append(len(P.cross_episode_pairs(pr, ep)))
        n_seq.append(len(torch.unique(ep[at_b])))
        n_frames.append(int(at_b.sum()))
    print(f"per step over {len(n_ref)} steps: frames at ref {summary(n_frames)}; reference pairs {summary(n_ref)}; "
          f"cross-sequence {summary(n_cross)}; sequences among ref frames {summary(n_seq)}; "
          f"cross share {np.sum(n_cross) / max(np.sum(n_ref), 1):.2f}")


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2], sys.argv[3], int(sys.argv[4]))
