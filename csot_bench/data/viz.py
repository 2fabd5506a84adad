"""Pictures of demos: camera frames with their label masks overlaid in fixed colours, plus a legend."""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
from PIL import Image, ImageDraw

from csot_bench.labels import MASK_LABELS

LABEL_COLOURS: dict[int, tuple[int, int, int]] = {
    0: (0, 0, 0),  # background: not tinted
    1: (30, 144, 255),  # arm: blue
    2: (255, 215, 0),  # hand: yellow
    3: (230, 25, 75),  # target: red
    4: (60, 180, 75),  # reference: green
    5: (240, 50, 230),  # distractor: magenta
}
"""Fixed overlay colour of every mask label (`csot_bench.labels.MASK_LABELS`)."""

_ALPHA = 0.55
_MIN_SIDE = 128
_TEXT = (235, 235, 235)
_BG = (24, 24, 24)


def overlay(rgb: np.ndarray, mask: np.ndarray, alpha: float = _ALPHA) -> np.ndarray:
    """Blend label colours into an (H, W, 3) uint8 image wherever the (H, W) mask is not background."""
    lut = np.zeros((256, 3), np.float32)
    for label, colour in LABEL_COLOURS.items():
        lut[label] = colour
    tinted = lut[mask]  # (H, W, 3)
    weight = np.where(mask[..., None] > 0, alpha, 0.0)
    return (rgb * (1 - weight) + tinted * weight).round().astype(np.uint8)


def _upscale(img: np.ndarray) -> Image.Image:
    pil = Image.fromarray(img)
    factor = max(1, int(np.ceil(_MIN_SIDE / max(img.shape[:2]))))
    return pil.resize((pil.width * factor, pil.height * factor), Image.NEAREST) if factor > 1 else pil


def legend(width: int) -> Image.Image:
    """A strip naming every label next to its colour."""
    img = Image.new("RGB", (max(width, 16), 22), _BG)
    draw = ImageDraw.Draw(img)
    x = 6
    for label, name in MASK_LABELS.items():
        draw.rectangle([x, 5, x + 11, 16], fill=LABEL_COLOURS[label], outline=_TEXT)
        draw.text((x + 15, 5), f"{label} {name}", fill=_TEXT)
        x += 20 + int(draw.textlength(f"{label} {name}")) + 8
    return img


def _stack(images: Sequence[Image.Image], horizontal: bool, pad: int = 2) -> Image.Image:
    if horizontal:
        w, h = sum(i.width for i in images) + pad * (len(images) - 1), max(i.height for i in images)
    else:
        w, h = max(i.width for i in images), sum(i.height for i in images) + pad * (len(images) - 1)
    out = Image.new("RGB", (w, h), _BG)
    pos = 0
    for img in images:
        out.paste(img, (pos, 0) if horizontal else (0, pos))
        pos += (img.width if horizontal else img.height) + pad
    return out


def _caption(text: str, width: int) -> Image.Image:
    probe = ImageDraw.Draw(Image.new("RGB", (1, 1)))
    img = Image.new("RGB", (max(width, int(probe.textlength(text)) + 8), 16), _BG)
    ImageDraw.Draw(img).text((4, 2), text, fill=_TEXT)
    return img


def strip(obs: Mapping[str, np.ndarray], cameras: Sequence[str], frames: Sequence[int], title: str) -> Image.Image:
    """Two rows per camera (RGB, RGB with mask overlay) over the chosen frames, with a title and a legend."""
    rows = []
    for cam in cameras:
        rgb, mask = obs[f"{cam}_rgb"], obs[f"{cam}_mask"]
        rows.append(_caption(f"{cam}  (frames {', '.join(map(str, frames))}; top RGB, bottom masks)", 16))
        rows.append(_stack([_upscale(rgb[t]) for t in frames], horizontal=True))
        rows.append(_stack([_upscale(overlay(rgb[t], mask[t])) for t in frames], horizontal=True))
    body = _stack(rows, horizontal=False)
    return _stack([_caption(title, body.width), body, legend(body.width)], horizontal=False)


def video_frame(obs: Mapping[str, np.ndarray], cameras: Sequence[str], t: int, title: str) -> np.ndarray:
    """One MP4 frame: per camera RGB and overlay side by side, a title and a legend; sides multiple of 16."""
    views = [
        _stack(
            [_upscale(obs[f"{c}_rgb"][t]), _upscale(overlay(obs[f"{c}_rgb"][t], obs[f"{c}_mask"][t]))], horizontal=True
        )
        for c in cameras
    ]
    body = _stack(views, horizontal=True)
    img = _stack([_caption(f"{title}  t={t}", body.width), body, legend(body.width)], horizontal=False)
    w, h = -(-img.width // 16) * 16, -(-img.height // 16) * 16
    canvas = Image.new("RGB", (w, h), _BG)
    canvas.paste(img, (0, 0))
    return np.asarray(canvas)
