"""Figures: learned state space coloured by reward / by sequence (paper Fig. 3-5), nearest-neighbour grid
(paper Fig. 6).  Pure matplotlib on numpy arrays (Agg backend: no display needed)."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

REWARD_COLORS = {-1.0: "#8c8c8c", 0.0: "#1f77b4", 1.0: "#d62728", 10.0: "#d62728"}


def _reward_colors(reward: np.ndarray):
    return [REWARD_COLORS.get(float(r), "#2ca02c") for r in reward]


def _save(fig, path, title: str, dpi: int) -> Path:
    if title:
        fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=dpi)
    plt.close(fig)
    return path


def _scatter(ax, states, colors, three_d, **kw):
    if three_d:
        ax.scatter(states[:, 0], states[:, 1], states[:, 2], c=colors, s=4, depthshade=False, **kw)
    elif states.shape[1] >= 2:
        ax.scatter(states[:, 0], states[:, 1], c=colors, s=4, **kw)
    else:
        ax.scatter(states[:, 0], np.zeros(len(states)), c=colors, s=4, **kw)


def state_space_figure(states: np.ndarray, reward: np.ndarray, episode: np.ndarray, path: str | Path,
                       title: str = "") -> Path:
    """Two panels: states coloured by reward (red: positive, grey: -1, blue: 0) and by sequence."""
    states = np.asarray(states, dtype=np.float32)
    three_d = states.shape[1] >= 3
    fig = plt.figure(figsize=(10, 4.6))
    kw = {"projection": "3d"} if three_d else {}
    ax1 = fig.add_subplot(1, 2, 1, **kw)
    _scatter(ax1, states, _reward_colors(reward), three_d)
    ax1.set_title("coloured by reward (red +, grey -1, blue 0)", fontsize=9)
    ax2 = fig.add_subplot(1, 2, 2, **kw)
    _, ep_idx = np.unique(episode, return_inverse=True)
    _scatter(ax2, states, plt.cm.tab20(ep_idx % 20), three_d)
    ax2.set_title("coloured by sequence", fontsize=9)
    return _save(fig, path, title, dpi=110)


def neighbour_grid_figure(frames, queries: np.ndarray, neighbours: np.ndarray, path: str | Path,
                          title: str = "") -> Path:
    """Rows: a query frame followed by its nearest neighbours in learned space (paper Fig. 6)."""
    n, k = neighbours.shape
    fig, axes = plt.subplots(n, k + 1, figsize=(1.3 * (k + 1), 1.3 * n), squeeze=False)
    for r in range(n):
        row = [queries[r], *neighbours[r]]
        for c, idx in enumerate(row):
            ax = axes[r, c]
            ax.imshow(np.asarray(frames[int(idx)]))
            ax.set_xticks([])
            ax.set_yticks([])
            if r == 0:
                ax.set_title("query" if c == 0 else f"nn {c}", fontsize=8)
            if c == 0:
                for side in ax.spines.values():
                    side.set_edgecolor("red")
                    side.set_linewidth(2)
    return _save(fig, path, title, dpi=100)


def reconstruction_figure(inputs: np.ndarray, reconstructions: np.ndarray, path: str | Path, title: str = "",
                          labels: list[str] | None = None) -> Path:
    """Top row: input frames (uint8 or [0, 1] floats, (n, H, W, 3)); bottom row: the autoencoder's
    reconstructions of them (the same layout, clipped to [0, 1]).  ``labels``: one caption per column."""
    inputs = np.asarray(inputs)
    inputs = inputs.astype(np.float32) / 255.0 if inputs.dtype == np.uint8 else inputs.astype(np.float32)
    recon = np.clip(np.asarray(reconstructions, dtype=np.float32), 0.0, 1.0)
    if inputs.shape != recon.shape or inputs.ndim != 4:
        raise ValueError(f"inputs {inputs.shape} and reconstructions {recon.shape} must both be (n, H, W, C)")
    n = len(inputs)
    fig, axes = plt.subplots(2, n, figsize=(1.6 * n, 3.5), squeeze=False)
    for c in range(n):
        for r, img in enumerate((inputs[c], recon[c])):
            ax = axes[r, c]
            ax.imshow(np.clip(img, 0.0, 1.0))
            ax.set_xticks([])
            ax.set_yticks([])
        if labels is not None:
            axes[0, c].set_title(labels[c], fontsize=7)
    axes[0, 0].set_ylabel("input", fontsize=8)
    axes[1, 0].set_ylabel("reconstruction", fontsize=8)
    return _save(fig, path, title, dpi=110)
