"""The env's rgb_array frame: the arm and capsule (where the backend has a scene), the last shake's
spectrogram and the belief as bars."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

__all__ = ["FRAME_SIZE", "render_frame"]

FRAME_SIZE = (480, 960)  # height, width; the scene (if any) takes the left half


def render_frame(scene: np.ndarray | None, audio: np.ndarray | None, probs: np.ndarray,
                 labels: Sequence[str], sample_rate: int = 48_000) -> np.ndarray:
    """uint8 (480, 960, 3). ``scene``: (480, 480, 3) image or None; ``audio``: (n, 2) at ``sample_rate`` or None."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    height, width = FRAME_SIZE
    panel_w = width - (height if scene is not None else 0)
    fig = Figure(figsize=(panel_w / 100, height / 100), dpi=100)
    canvas = FigureCanvasAgg(fig)
    spec_ax, bar_ax = fig.subplots(2, 1, gridspec_kw={"height_ratios": (1, 1)})
    if audio is not None and len(audio) >= 1024:
        x = audio[:, 0].astype(np.float64)
        frames = np.lib.stride_tricks.sliding_window_view(x, 1024)[::256] * np.hanning(1024)
        db = 20 * np.log10(np.abs(np.fft.rfft(frames, axis=1)).T + 1e-9)
        spec_ax.imshow(db, origin="lower", aspect="auto", cmap="magma", vmin=-80, vmax=20,
                       extent=(0, len(x) / sample_rate, 0, sample_rate / 2000))
    spec_ax.set_title("last shake, left ear", fontsize=8)
    spec_ax.set_ylabel("kHz", fontsize=7)
    spec_ax.tick_params(labelsize=6)
    bar_ax.bar(range(len(labels)), probs, color="tab:orange")
    bar_ax.set_ylim(0, 1)
    bar_ax.set_xticks(range(len(labels)), labels, rotation=45, fontsize=6)
    bar_ax.set_title("belief", fontsize=8)
    bar_ax.tick_params(labelsize=6)
    fig.tight_layout()
    canvas.draw()
    panel = np.asarray(canvas.buffer_rgba())[..., :3]
    frame = np.full((height, width, 3), 255, dtype=np.uint8)
    if scene is not None:
        frame[:, :height] = scene[:height, :height]
        frame[:, height:] = panel[:height, :panel_w]
    else:
        frame[:] = panel[:height, :width]
    return frame
