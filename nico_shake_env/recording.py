"""The audio of one :class:`ShakeCommand`, as every backend returns it."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .commands import ShakeCommand

__all__ = ["SAMPLE_RATE", "Recording", "loudest_window", "segments"]

SAMPLE_RATE = 48_000  # the paper: 48 kHz stereo from the two ear microphones


def loudest_window(audio: np.ndarray, n: int) -> np.ndarray:
    """The ``n`` consecutive samples of ``audio`` [shape=(samples, channels)] with the most energy.

    All of it when it holds ``n`` samples or fewer. How the paper's protocol trims a shake to 625 ms.
    """
    if len(audio) <= n:
        return audio
    energy = np.concatenate([[0.0], np.cumsum(np.square(audio, dtype=np.float64).sum(axis=1))])
    start = int(np.argmax(energy[n:] - energy[:-n]))
    return audio[start : start + n]


def segments(bounds) -> tuple[tuple[int, int], ...]:
    """One (start, stop) sample range per shake from the n + 1 boundaries of n shakes."""
    return tuple((int(a), int(b)) for a, b in zip(bounds[:-1], bounds[1:], strict=True))


@dataclass(frozen=True)
class Recording:
    """What the ears heard and what the arm did during one command.

    Attributes
    ----------
    audio : np.ndarray [shape=(samples, 2), dtype=float32]
        Left and right ear.
    sample_rate : int
    segments : tuple of (start, stop)
        One sample range per shake, in order, covering the audio.
    joints : dict of str -> np.ndarray [shape=(frames,)]
        Joint angles in degrees (e.g. ``"l_elbow_y"``, ``"l_wrist_z"``) at ``joint_times_s``.
    joint_times_s : np.ndarray [shape=(frames,)]
        Seconds from the start of the audio.
    command : ShakeCommand
    capsule_id : str or None
        None where the backend does not know what it holds (the real robot).
    clip_ids : tuple of str or None
        For replayed audio heard exactly as recorded: the dataset clip of each shake (lets a listener cache
        what it computed from a clip). None for live audio or audio with noise mixed in.
    """

    audio: np.ndarray
    sample_rate: int
    segments: tuple[tuple[int, int], ...]
    command: ShakeCommand
    joints: dict[str, np.ndarray] = field(default_factory=dict)
    joint_times_s: np.ndarray = field(default_factory=lambda: np.zeros(0))
    capsule_id: str | None = None
    clip_ids: tuple[str, ...] | None = None

    def __post_init__(self) -> None:
        audio = self.audio
        if audio.ndim != 2 or audio.shape[1] != 2 or audio.dtype != np.float32:
            raise ValueError(f"Recording.audio must be float32 of shape (samples, 2), got {audio.dtype} "
                             f"{audio.shape}")
        if len(self.segments) != self.command.count:
            raise ValueError(f"Recording.segments has {len(self.segments)} ranges for {self.command.count} shakes")
        for start, stop in self.segments:
            if not 0 <= start < stop <= len(audio):
                raise ValueError(f"Recording.segments range ({start}, {stop}) is outside 0..{len(audio)}")

    def shake(self, index: int) -> np.ndarray:
        """The audio of shake ``index``: float32 (samples, 2)."""
        start, stop = self.segments[index]
        return self.audio[start:stop]
