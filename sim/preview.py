"""Contact sheet of a dataset: rows = episodes, columns = frames spread over each episode.

    python -m sim.preview data/mobile_robot-64px            # writes data/mobile_robot-64px/preview.png
    python -m sim.preview data/mobile_robot-64px -o sheet.png --episodes 4 --frames 8
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path

import numpy as np
from PIL import Image, ImageDraw, ImageFont

from sim.dataset_reader import load_dataset

LABEL_HEIGHT = 14
PAD = 4


def _spread(n: int, k: int) -> list[int]:
    """``k`` indices spread evenly over ``range(n)`` (first and last included), without repeats."""
    if k >= n:
        return list(range(n))
    return sorted(set(np.linspace(0, n - 1, k).round().astype(int).tolist()))


def make_preview(dataset_dir: str | os.PathLike, out_png: str | os.PathLike | None = None, episodes: int = 6,
                 frames_per_episode: int = 6, cell: int = 128) -> Path:
    """Write a PNG contact sheet of ``dataset_dir`` (default ``<dataset_dir>/preview.png``).

    Episodes and frames are spread evenly over the dataset and over each episode; every cell is labelled
    ``e<episode> t<step> r<reward>``; cells are scaled to ``cell`` pixels (nearest neighbour).
    """
    ds = load_dataset(dataset_dir, verify_checksums=False)
    out = Path(out_png) if out_png is not None else Path(dataset_dir) / "preview.png"
    starts = ds.episode_starts
    rows = _spread(ds.num_episodes, episodes)
    cols = max(1, frames_per_episode)
    width = PAD + cols * (cell + PAD)
    height = PAD + len(rows) * (cell + LABEL_HEIGHT + PAD)
    sheet = Image.new("RGB", (width, height), (255, 255, 255))
    draw = ImageDraw.Draw(sheet)
    font = ImageFont.load_default()
    for r, e in enumerate(rows):
        first, end = int(starts[e]), int(starts[e + 1])
        for c, t in enumerate(_spread(end - first, cols)):
            i = first + t
            img = Image.fromarray(np.asarray(ds.frames[i])).resize((cell, cell), Image.NEAREST)
            x = PAD + c * (cell + PAD)
            y = PAD + r * (cell + LABEL_HEIGHT + PAD)
            sheet.paste(img, (x, y))
            a = ds.arrays
            label = f"e{int(a['episode'][i])} t{int(a['step'][i])} r{float(a['reward'][i]):g}"
            draw.text((x + 1, y + cell + 1), label, fill=(0, 0, 0), font=font)
    out.parent.mkdir(parents=True, exist_ok=True)
    sheet.save(out)
    return out


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description="Write a contact sheet (PNG) of a dataset folder.")
    parser.add_argument("dataset_dir")
    parser.add_argument("-o", "--out", default=None, help="output PNG (default: <dataset_dir>/preview.png)")
    parser.add_argument("--episodes", type=int, default=6)
    parser.add_argument("--frames", type=int, default=6, help="frames per episode")
    parser.add_argument("--cell", type=int, default=128, help="cell size in pixels")
    args = parser.parse_args(argv)
    print(make_preview(args.dataset_dir, args.out, args.episodes, args.frames, args.cell))


if __name__ == "__main__":
    main()
