"""Replaying a recorded dataset as if the robot were shaking: the backend agents train on.

An episode is one recorded hand-over: ``load(capsule, rng)`` draws one of the capsule's hand-overs (or takes
``handover=``) and plays only its clips, as a real episode never mixes two hand-overs. ``shake(command)``
returns, for each of the command's shakes, a clip of that hand-over at the nearest recorded movement.
*Nearest* is lexicographic: first the recorded wrist angle closest to the command's, then, among those clips,
the recorded frequency closest on a log scale; a command farther than ``max_angle_deg`` or a factor
``max_frequency_ratio`` from anything recorded is an error that lists what the dataset holds. Among the
repetitions of that movement the Generator draws without replacement, so a clip is not repeated within an
episode (one ``load``) until all have been used. External noise is mixed in at ``noise_gain`` as the
simulator does.

No audio is held: a clip is read when it is heard, and not at all by a listener that knows it already
(``Recording.clip_ids``, read lazily), so a replay process's memory does not grow with its dataset.
"""

from __future__ import annotations

import warnings
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from ..audio.mixing import ExternalNoise
from ..capsules import Capsule
from ..commands import ShakeCommand
from ..dataset import DatasetError, open_dataset
from ..recording import Recording, segments

__all__ = ["ReplayBackend"]

class ReplayBackend:
    """Clips of a dataset folder, served shake by shake.

    Parameters
    ----------
    dataset_dir : path
    seed : int, optional
        Seeds the Generator used when ``load`` is given none.
    noise_gain, noise_dir :
        As for :class:`~nico_shake_env.backends.SimBackend`.

    ``handover`` is the recorded hand-over being played (after ``load``).
    """

    name = "replay"
    _warned: set[tuple] = set()  # (manifest, neighbour commands) already warned about, once per process

    def __init__(
        self,
        dataset_dir: str | Path,
        seed: int | None = None,
        *,
        noise_gain: float = 0.0,
        noise_dir: str | Path | None = None,
        max_angle_deg: float = 22.5,
        max_frequency_ratio: float = 1.5,
    ) -> None:
        if not (Path(dataset_dir) / "dataset.json").is_file():
            raise FileNotFoundError(
                f"no dataset in {dataset_dir} (dataset.json is missing). The canonical data, the env's default, ship "
                "in recordings/canonical and are recorded again by `python -m nico_shake_env.jobs.data`; any other "
                f"dataset by `python -m nico_shake_env.record --out {dataset_dir} --protocol grid ...`")
        self.noise = ExternalNoise(noise_gain, noise_dir)
        self.dataset = open_dataset(dataset_dir)
        self.sample_rate = _check_replayable(self.dataset)
        self._rng = np.random.default_rng(seed)
        self._max_angle = max_angle_deg
        self._max_ratio = max_frequency_ratio
        self._by_capsule: dict[str, dict[int, list[int]]] = {}  # capsule -> hand-over -> row indices
        for i, row in enumerate(self.dataset.rows):
            self._by_capsule.setdefault(row.capsule_id, {}).setdefault(int(row.handover), []).append(i)
        # clip keys carry the manifest: a dataset re-recorded into the same folder is never taken for the old one
        self._key_prefix = self.dataset.manifest_sha256[:16]
        self._capsule: str | None = None
        self.handover: int | None = None
        self._unused: dict[tuple[float, float], list[int]] = {}

    @property
    def capsule_ids(self) -> tuple[str, ...]:
        return tuple(self._by_capsule)

    @property
    def sim_version(self) -> str | None:
        """The simulator version the dataset was recorded with (None for robot or imported audio)."""
        return self.dataset.sim_version

    @property
    def settings(self) -> dict:
        """The dataset replayed (folder and manifest sha256) and the external noise."""
        return {"dataset": str(self.dataset.root), "manifest_sha256": self.dataset.manifest_sha256,
                "noise_gain": self.noise.gain}

    def check_commands(self, commands: Sequence[ShakeCommand], capsule_ids: Sequence[str] | None = None) -> None:
        """Refuse commands that some capsule holds nothing near (naming them and what the dataset holds), and
        warn once about those that a neighbouring recorded movement serves."""
        far, near = {}, set()
        for capsule_id, handover in ((c, h) for c in capsule_ids or self.capsule_ids for h in self._handovers(c)):
            movements = self._movements_of(capsule_id, handover)
            for command in commands:
                try:
                    held = _nearest(movements, command, self._max_angle, self._max_ratio)
                except ValueError:
                    far.setdefault((command.angle_deg, command.frequency_hz), (capsule_id, handover))
                    continue
                if held != (command.angle_deg, command.frequency_hz):
                    near.add(((command.angle_deg, command.frequency_hz), held))
        if far:
            capsule_id, handover = next(iter(far.values()))
            raise ValueError(f"dataset {self.dataset.root} cannot serve the movements (angle_deg, frequency_hz) "
                             f"{sorted(far)} (e.g. for {capsule_id}, hand-over {handover}): it holds "
                             f"{sorted(self._movements_of(capsule_id, handover))}; give the env a grid of "
                             "those (angles=..., frequencies=...) or record them")
        key = (self.dataset.manifest_sha256, tuple(sorted(near)))
        if near and key not in ReplayBackend._warned:
            ReplayBackend._warned.add(key)
            pairs = ", ".join(f"{w} by {h}" for w, h in sorted(near))
            warnings.warn(f"dataset {self.dataset.root} serves some movements (angle_deg, frequency_hz) with the "
                          f"nearest recorded one: {pairs}", stacklevel=2)

    def repetitions(self) -> int:
        """The fewest clips any hand-over holds of one movement: how many shakes of one command stay fresh."""
        counts: dict[tuple, int] = {}
        for row in self.dataset.rows:
            key = (row.capsule_id, row.handover, row.angle_deg, row.frequency_hz)
            counts[key] = counts.get(key, 0) + 1
        return min(counts.values())

    def handovers(self, capsule_id: str) -> tuple[int, ...]:
        """The recorded hand-overs of ``capsule_id``."""
        return tuple(self._handovers(capsule_id))

    def load(self, capsule_or_id: Capsule | str, rng: np.random.Generator | None = None, *,
             noise_gain: float | None = None, handover: int | None = None) -> None:
        """Start an episode with ``capsule`` (an id the dataset holds): hand-over ``handover``, or one drawn."""
        capsule_id = capsule_or_id.id if isinstance(capsule_or_id, Capsule) else capsule_or_id
        held = self._handovers(capsule_id)
        if rng is not None:
            self._rng = rng
        if handover is None:
            handover = held[int(self._rng.integers(len(held)))]
        elif handover not in held:
            raise ValueError(f"dataset {self.dataset.root} holds hand-overs {held} of {capsule_id}, not {handover!r}")
        if noise_gain is not None:
            self.noise.gain = noise_gain
        self._movements = self._movements_of(capsule_id, handover)
        self._capsule, self.handover = capsule_id, int(handover)
        self._unused = {}
        self._nearest: dict[tuple[float, float], tuple[float, float]] = {}

    def recorded_room(self) -> tuple[float, float]:
        """The loaded hand-over's room as recorded (``noise_gain``, ``room_level_dbfs`` of its rows; NaN where not
        stored)."""
        row = self.dataset.rows[self._by_capsule[self._capsule][self.handover][0]]
        return row.noise_gain, row.room_level_dbfs

    def _handovers(self, capsule_id: str) -> list[int]:
        if capsule_id not in self._by_capsule:
            raise ValueError(f"dataset {self.dataset.root} has no clips of capsule {capsule_id!r}; it holds: "
                             f"{', '.join(self._by_capsule)}")
        return sorted(self._by_capsule[capsule_id])

    def _movements_of(self, capsule_id: str, handover: int) -> dict[tuple[float, float], list[int]]:
        """The clip indices of one hand-over of ``capsule_id`` by recorded (angle_deg, frequency_hz)."""
        movements: dict[tuple[float, float], list[int]] = {}
        for i in self._by_capsule[capsule_id][handover]:
            row = self.dataset.rows[i]
            movements.setdefault((row.angle_deg, row.frequency_hz), []).append(i)
        return movements

    def _movement(self, command: ShakeCommand) -> tuple[float, float]:
        """The recorded (angle, frequency) nearest to ``command`` (see the module docstring)."""
        wanted = (command.angle_deg, command.frequency_hz)
        if wanted not in self._nearest:
            try:
                self._nearest[wanted] = _nearest(self._movements, command, self._max_angle, self._max_ratio)
            except ValueError as exc:
                raise ValueError(f"dataset {self.dataset.root}, capsule {self._capsule}: {exc}") from None
        return self._nearest[wanted]

    def shake(self, command: ShakeCommand) -> Recording:
        """One recorded clip per shake of ``command``, concatenated."""
        if self._capsule is None:
            raise RuntimeError("ReplayBackend.shake called before load(capsule)")
        key = self._movement(command)
        chosen = []
        for _ in range(command.count):
            pool = self._unused.get(key)
            if not pool:  # every repetition has been heard: start over
                pool = self._unused[key] = list(self._movements[key])
            chosen.append(pool.pop(int(self._rng.integers(len(pool)))))
        rows = [self.dataset.rows[i] for i in chosen]
        bounds = np.cumsum([0] + [row.n_samples for row in rows])

        def read() -> np.ndarray:
            parts = [self.dataset.audio(i) for i in chosen]
            return np.ascontiguousarray(np.concatenate(parts) if len(parts) > 1 else parts[0], dtype=np.float32)

        mixed = self.noise.gain > 0
        return Recording(
            audio=self.noise.mix(read(), self._rng, self.sample_rate) if mixed else read,
            sample_rate=self.sample_rate,
            segments=segments(bounds),
            command=command,
            capsule_id=self._capsule,
            clip_ids=None if mixed else tuple(f"{self._key_prefix}/{row.clip_id}" for row in rows),
            n_samples=int(bounds[-1]),
        )

    def render(self) -> None:
        """A replayed clip has no scene to show."""
        return None

    def close(self) -> None:
        self._capsule = self.handover = None


def _nearest(movements, command: ShakeCommand, max_angle: float, max_ratio: float) -> tuple[float, float]:
    """The (angle, frequency) of ``movements`` nearest to ``command``: the closest angle, then the closest
    frequency on a log scale; ValueError where that is farther than ``max_angle`` or a factor ``max_ratio``."""
    held = sorted(movements)
    angles = np.array(sorted({a for a, _ in held}))
    angle = float(angles[np.argmin(np.abs(angles - command.angle_deg))])
    freqs = np.array([f for a, f in held if a == angle])
    freq = float(freqs[np.argmin(np.abs(np.log(freqs / command.frequency_hz)))])
    ratio = max(freq, command.frequency_hz) / min(freq, command.frequency_hz)
    if abs(angle - command.angle_deg) > max_angle or ratio > max_ratio:
        raise ValueError(f"nothing recorded near {command}; recorded (angle_deg, frequency_hz): {held}")
    return angle, freq


def _check_replayable(dataset) -> int:
    """The one sample rate of a dataset that can be replayed by command; errors name the row."""
    if not dataset.rows:
        raise DatasetError(f"{dataset.root / 'manifest.csv'}: no clips to replay")
    rate = int(dataset.sample_rate or dataset.rows[0].sample_rate)
    for i, row in enumerate(dataset.rows):
        if not (np.isfinite(row.angle_deg) and np.isfinite(row.frequency_hz)):
            raise DatasetError(f"{dataset.where(i)}: no movement (angle_deg, frequency_hz), so shakes cannot be "
                               "replayed by command; imported audio trains sensing cores (classifiers.paper)")
        if row.sample_rate != rate or row.channels != 2 or row.n_samples == 0:
            raise DatasetError(f"{dataset.where(i)}: replay needs stereo clips at one sample rate ({rate} Hz) "
                               f"with samples; this row has {row.channels} channels, {row.n_samples} samples "
                               f"at {row.sample_rate} Hz")
    return rate
