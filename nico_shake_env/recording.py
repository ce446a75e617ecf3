"""The audio of one :class:`ShakeCommand`, as every backend returns it."""

from __future__ import annotations

from collections.abc import Callable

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


class Recording:
    """What the ears heard and what the arm did during one command.

    Attributes
    ----------
    audio : np.ndarray [shape=(samples, 2), dtype=float32]
        Left and right ear. A backend may pass a function that reads it instead (with ``n_samples``): it is read
        the first time ``audio`` or ``shake(i)`` is asked for, so a listener that knows a clip already
        (``clip_ids``) never decodes it.
    sample_rate : int
    segments : tuple of (start, stop)
        One sample range per shake, in order, covering the audio.
    command : ShakeCommand
    joints : dict of str -> np.ndarray [shape=(frames,)]
        Joint angles in degrees (e.g. ``"l_elbow_y"``, ``"l_wrist_z"``) at ``joint_times_s``.
    joint_times_s : np.ndarray [shape=(frames,)]
        Seconds from the start of the audio.
    capsule_id : str or None
        None where the backend does not know what it holds (the real robot).
    clip_ids : tuple of str or None
        For replayed audio heard exactly as recorded: the dataset clip of each shake (lets a listener cache
        what it computed from a clip). None for live audio or audio with noise mixed in.
    """

    __slots__ = ("_audio", "_read", "capsule_id", "clip_ids", "command", "joint_times_s", "joints", "n_samples",
                 "sample_rate", "segments")

    def __init__(self, audio: np.ndarray | Callable[[], np.ndarray], sample_rate: int,
                 segments: tuple[tuple[int, int], ...], command: ShakeCommand, *,
                 joints: dict[str, np.ndarray] | None = None, joint_times_s: np.ndarray | None = None,
                 capsule_id: str | None = None, clip_ids: tuple[str, ...] | None = None,
                 n_samples: int | None = None) -> None:
        self._read, self._audio = (audio, None) if callable(audio) else (None, audio)
        if self._audio is not None:
            n_samples = len(self._audio)
            self._check(self._audio)
        elif n_samples is None:
            raise ValueError("Recording with audio read later needs n_samples")
        self.n_samples = int(n_samples)
        self.sample_rate = sample_rate
        self.segments = segments
        self.command = command
        self.joints = joints or {}
        self.joint_times_s = np.zeros(0) if joint_times_s is None else joint_times_s
        self.capsule_id = capsule_id
        self.clip_ids = clip_ids
        if len(segments) != command.count:
            raise ValueError(f"Recording.segments has {len(segments)} ranges for {command.count} shakes")
        for start, stop in segments:
            if not 0 <= start < stop <= self.n_samples:
                raise ValueError(f"Recording.segments range ({start}, {stop}) is outside 0..{self.n_samples}")

    @staticmethod
    def _check(audio: np.ndarray) -> None:
        if audio.ndim != 2 or audio.shape[1] != 2 or audio.dtype != np.float32:
            raise ValueError(f"Recording.audio must be float32 of shape (samples, 2), got {audio.dtype} "
                             f"{audio.shape}")

    @property
    def audio(self) -> np.ndarray:
        if self._audio is None:
            audio = self._read()
            self._check(audio)
            if len(audio) != self.n_samples:
                raise ValueError(f"Recording.audio read {len(audio)} samples where {self.n_samples} were announced")
            self._audio, self._read = audio, None
        return self._audio

    def shake(self, index: int) -> np.ndarray:
        """The audio of shake ``index``: float32 (samples, 2)."""
        start, stop = self.segments[index]
        return self.audio[start:stop]
