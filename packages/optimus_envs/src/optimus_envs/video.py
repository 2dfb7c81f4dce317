"""Write rollouts as mp4 videos (PyAV's bundled FFmpeg) and PNG contact sheets (Pillow)."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import av
import numpy as np
from PIL import Image, ImageDraw

from optimus_envs.errors import InvalidInputError


def write_mp4(frames: Sequence[np.ndarray], path: Path, fps: int = 20) -> Path:
    """Encode ``(H, W, 3)`` uint8 frames as H.264 mp4."""
    if not frames:
        raise InvalidInputError("No frames to write.")
    height, width = frames[0].shape[:2]
    path.parent.mkdir(parents=True, exist_ok=True)
    with av.open(str(path), mode="w") as container:
        stream = container.add_stream("libx264", rate=fps)
        # H.264 with yuv420p needs even dimensions.
        stream.width, stream.height = width - width % 2, height - height % 2
        stream.pix_fmt = "yuv420p"
        stream.options = {"crf": "23"}
        for frame in frames:
            image = np.ascontiguousarray(frame[: stream.height, : stream.width])
            for packet in stream.encode(av.VideoFrame.from_ndarray(image, format="rgb24")):
                container.mux(packet)
        for packet in stream.encode():
            container.mux(packet)
    return path


def contact_sheet(
    frames: Sequence[np.ndarray],
    path: Path,
    num_tiles: int = 12,
    columns: int = 4,
    labels: Sequence[str] | None = None,
) -> Path:
    """A PNG grid of ``num_tiles`` frames spaced evenly through the rollout."""
    if not frames:
        raise InvalidInputError("No frames for a contact sheet.")
    picks = np.linspace(0, len(frames) - 1, min(num_tiles, len(frames))).round().astype(int)
    height, width = frames[0].shape[:2]
    rows = int(np.ceil(len(picks) / columns))
    sheet = Image.new("RGB", (columns * width, rows * height), (255, 255, 255))
    draw = ImageDraw.Draw(sheet)
    for tile, frame_index in enumerate(picks):
        x, y = (tile % columns) * width, (tile // columns) * height
        sheet.paste(Image.fromarray(frames[frame_index]), (x, y))
        label = labels[frame_index] if labels is not None else f"t={frame_index}"
        draw.text((x + 6, y + 4), label, fill=(0, 0, 0))
    path.parent.mkdir(parents=True, exist_ok=True)
    sheet.save(path)
    return path
