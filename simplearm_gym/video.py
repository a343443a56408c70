"""Episode videos: front and wrist views side by side, demonstration frames bordered."""

from __future__ import annotations

from pathlib import Path
from typing import Iterable

import numpy as np

DEMO_BORDER = np.array([255, 200, 0], dtype=np.uint8)


def compose_frame(frame: dict, border: int = 4) -> np.ndarray:
    """One video frame from an ``info["frames"]`` entry (or an observation)."""
    front = frame["front_rgb"]
    wrist = frame.get("wrist_rgb")  # absent from frames recorded with frame_views="front"
    img = np.concatenate([front, np.zeros_like(front) if wrist is None else wrist], axis=1).copy()
    if frame.get("demonstration"):
        img[:border], img[-border:], img[:, :border], img[:, -border:] = (DEMO_BORDER,) * 4
    return img


def write_video(frames: Iterable[dict], path: str | Path, fps: int = 10) -> Path:
    """Write frames (dicts with front_rgb and wrist_rgb) to an mp4 with imageio-ffmpeg."""
    import imageio.v2 as imageio

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    images = [compose_frame(f) for f in frames]
    if not images:
        raise ValueError("write_video: no frames to write")
    with imageio.get_writer(path, fps=fps, codec="libx264", quality=7, macro_block_size=16) as w:
        for im in images:
            w.append_data(im)
    return path
