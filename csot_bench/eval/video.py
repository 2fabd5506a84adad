"""MP4 rollout videos with the instruction drawn on every frame (imageio + PIL)."""

from __future__ import annotations

import imageio.v2 as imageio
import numpy as np
from PIL import Image, ImageDraw


def annotate(frame: np.ndarray, text: str, footer: str | None = None) -> np.ndarray:
    """The frame with a black band above it holding `text` (and `footer`, e.g. the outcome, at the right)."""
    h, w = frame.shape[:2]
    band = 14
    img = Image.new("RGB", (w, h + band), (0, 0, 0))
    img.paste(Image.fromarray(frame), (0, band))
    draw = ImageDraw.Draw(img)
    draw.text((2, 1), text, fill=(255, 255, 255))
    if footer:
        draw.text((max(w - 7 * len(footer) - 2, 2), 1), footer, fill=(255, 210, 0))
    return np.asarray(img)


def write_video(path: str, frames: list[np.ndarray], instruction: str, success: bool, fps: int = 20) -> None:
    """Write `frames` (H, W, 3) uint8 as an MP4 with the instruction overlaid; the last frame says the outcome."""
    out = [annotate(f, instruction) for f in frames]
    out += [annotate(frames[-1], instruction, "success" if success else "failure")] * (fps // 2)
    h, w = out[0].shape[:2]
    pad_h, pad_w = (-h) % 16, (-w) % 16  # codec-friendly size
    if pad_h or pad_w:
        out = [np.pad(f, ((0, pad_h), (0, pad_w), (0, 0))) for f in out]
    with imageio.get_writer(path, fps=fps, codec="libx264", macro_block_size=1) as writer:
        for f in out:
            writer.append_data(f)
