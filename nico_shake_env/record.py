"""Record a dataset from a backend: ``python -m nico_shake_env.record --out DIR [...]``.

The unit of work is an *episode*: one capsule handed over once and shaken ``--shakes`` times, each shake
one clip. An episode's Generator is derived from the dataset seed, the capsule and the hand-over
(``default_rng([seed, capsule_index, handover])``), so 1 worker and N workers write identical files, and a
resumed run re-simulates an interrupted episode exactly and writes only its missing clips.

Protocols:

- ``paper``: 30 capsules, 2 hand-overs, 18 shakes per hand-over (9 with the wrist at 0 degrees, then 9 at
  90), at 1 Hz; each clip is the 625 ms of its shake that hold the most energy, as the paper trimmed them.
- ``grid``: the env's grid of angles and frequencies, cycled through ``--shakes`` per hand-over and played angle
  by angle, so the wrist turns twice a hand-over rather than every third shake (the turns' pre-roll had been
  11.5 % of a 72-shake hand-over's physics steps); each clip is one whole shake (``1 / frequency`` seconds), as the
  env hears it.
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from tqdm import tqdm

from .audio.mixing import ExternalNoise, room_level_dbfs
from .backends import make_backend
from .capsules import CAPSULES, MATERIALS, get_capsule
from .cli import ArgumentParser, at_least, refuses_bad_input
from .commands import DEFAULT_ANGLES_DEG, DEFAULT_FREQUENCIES_HZ, ShakeCommand
from .dataset import DatasetWriter
from .parallel import EXECUTORS, ordered_map
from .recording import loudest_window

__all__ = ["PAPER_CLIP_S", "Episode", "main", "plan_episodes", "record", "record_command"]

PAPER_CLIP_S = 0.625  # the paper: each signal trimmed to 625 ms
BACKENDS = ("sim", "nico")  # the backends that make new audio (replay only plays what is recorded)


@dataclass(frozen=True)
class Episode:
    """One hand-over of one capsule and the shakes it gets."""

    capsule_id: str
    handover: int
    commands: tuple[ShakeCommand, ...]

    def clip_id(self, shake_index: int) -> str:
        return f"{self.capsule_id}_h{self.handover}_s{shake_index:02d}"

    @property
    def group(self) -> str:
        """The manifest's ``group`` of its clips: they stay on one side of a split."""
        return f"{self.capsule_id}/h{self.handover}"

    @property
    def order(self) -> list[str]:
        """The movements of its shakes in the order played (``dataset.json``'s ``handover_order``)."""
        return [c.movement for c in self.commands]


def plan_episodes(protocol: str, capsule_ids: Sequence[str], *, shakes: int | None, handovers: int) -> list[Episode]:
    """The episodes of ``protocol`` for ``capsule_ids``."""
    if protocol == "paper":
        n = shakes or 18
        commands = tuple(ShakeCommand(0.0 if i < (n + 1) // 2 else 90.0, 1.0, 1) for i in range(n))
    elif protocol == "grid":
        cells = list(itertools.product(DEFAULT_ANGLES_DEG, DEFAULT_FREQUENCIES_HZ))
        cycle = itertools.islice(itertools.cycle(cells), shakes or len(cells))
        commands = tuple(ShakeCommand(a, f, 1) for a, f in sorted(cycle, key=lambda cell: cell[0]))
    else:
        raise ValueError(f"unknown protocol {protocol!r}; choose 'paper' or 'grid'")
    return [Episode(cid, h, commands) for cid in capsule_ids for h in range(handovers)]


_BACKEND = None  # one backend per worker process, reused across episodes
_NOISE = ExternalNoise()  # the external noise the recorder mixes in, per worker process
NOISE_STREAM = 1  # a hand-over's noise Generator: default_rng([seed, capsule_index, handover, NOISE_STREAM])


def _run_episode(job: tuple) -> tuple[list[tuple[int, np.ndarray]], dict]:
    """Shake one episode: ([(shake_index, audio (samples, 2))], its rows' noise fields), clips trimmed to ``clip_s``
    if given. With a noise range (low, high), the hand-over's gain g is drawn from its own noise Generator, the
    room heard before the first shake (:func:`~nico_shake_env.audio.mixing.room_level_dbfs`), and every clip mixed
    with external noise at g after the backend made it (the paper's mixing), so the shakes are those of the
    recording without noise."""
    global _BACKEND
    backend_name, options, episode, seed, clip_s, noise_range = job
    if _BACKEND is None:
        _BACKEND = make_backend(backend_name, **options)
    capsule_index = next(i for i, c in enumerate(CAPSULES) if c.id == episode.capsule_id)
    _BACKEND.load(episode.capsule_id, rng=np.random.default_rng([seed, capsule_index, episode.handover]))
    fields = {}
    if noise_range is not None:
        noise_rng = np.random.default_rng([seed, capsule_index, episode.handover, NOISE_STREAM])
        _NOISE.gain = float(noise_rng.uniform(*noise_range))
        fields = {"noise_gain": _NOISE.gain, "room_level_dbfs": room_level_dbfs(_NOISE, noise_rng)}
    clips = []
    for i, command in enumerate(episode.commands):
        audio = _BACKEND.shake(command).audio
        if clip_s:
            audio = loudest_window(audio, int(round(clip_s * _BACKEND.sample_rate)))
        if noise_range is not None:
            audio = _NOISE.mix(audio, noise_rng, _BACKEND.sample_rate)
        clips.append((i, audio))
    return clips, fields


def record(
    out: str | Path,
    *,
    backend: str = "sim",
    protocol: str = "paper",
    capsules: Sequence[str] | None = None,
    shakes: int | None = None,
    handovers: int = 2,
    seed: int = 0,
    workers: int = 1,
    progress: bool = True,
    backend_options: dict | None = None,
    executor: str = "local",
    ray_address: str | None = None,
    stop=None,
    noise_gain: tuple[float, float] | None = None,
) -> Path:
    """Record (or resume recording) a dataset into ``out``; returns ``out``.

    ``backend_options`` go to the backend's constructor (e.g. ``dummy_io=True, audio_file=...`` for the
    robot's dry run). The robot records in this process, with one worker, hand-over by hand-over. Hand-overs
    run on ``workers`` local processes or, with ``executor="ray"``, as Ray tasks (``ray_address``: a running
    cluster); either way this process writes their clips in the plan's order, so the files do not depend on it.
    ``stop`` (a ``threading`` or ``multiprocessing`` Event): once set, recording ends after the hand-over being written;
    with one worker nothing more is simulated, and a later call resumes the rest. ``noise_gain`` (low, high): each
    hand-over in a room of its own, external noise at a gain drawn uniformly from it mixed into its clips, the gain
    and the room's level stored in its rows (``noise_gain``, ``room_level_dbfs``).
    """
    global _BACKEND
    for name, value, least in (("shakes", shakes, 1), ("handovers", handovers, 1), ("seed", seed, 0),
                               ("workers", workers, 1)):
        if value is not None or name != "shakes":
            at_least(name, value, least)
    if noise_gain is not None:
        noise_gain = tuple(float(g) for g in noise_gain)
        if len(noise_gain) != 2 or not 0.0 <= noise_gain[0] <= noise_gain[1] <= 1.0:
            raise ValueError(f"noise_gain (--noise-gain LOW HIGH) must be 0 <= low <= high <= 1, got {noise_gain}")
    if backend not in BACKENDS:
        raise ValueError(f"unknown backend {backend!r}; valid: {', '.join(BACKENDS)}")
    if backend == "nico" and (workers > 1 or executor != "local"):
        raise ValueError("the robot records with one local worker (there is one arm)")
    options = dict(backend_options or {})
    if capsules is not None and not list(capsules):
        raise ValueError("capsules (--capsules) is empty; name at least one capsule, or none for all of them")
    capsule_ids = [get_capsule(c).id for c in (capsules or [c.id for c in CAPSULES])]
    if twice := sorted({c for c in capsule_ids if capsule_ids.count(c) > 1}):
        raise ValueError(f"capsules names {twice} more than once; name each capsule once")
    episodes = plan_episodes(protocol, capsule_ids, shakes=shakes, handovers=handovers)
    clip_s = PAPER_CLIP_S if protocol == "paper" else None
    _BACKEND = settings = make_backend(backend, **options)  # this process's backend; workers make their own
    writer = DatasetWriter(out, {
        "backend": backend,
        "backend_settings": settings.settings,
        "sample_rate": settings.sample_rate,
        "seed": seed,
        "protocol": protocol,
        "clip_s": clip_s,
        "capsules": capsule_ids,
        "handovers": handovers,
        "shakes": len(episodes[0].commands) if episodes else 0,
        "handover_holds": _movement_counts(episodes[0].commands) if episodes else {},
        "handover_order": episodes[0].order if episodes else [],
        "materials": list(MATERIALS),
        "physics": "every clip has its own physics (no event list is re-rendered)",
        "noise_gain": None if noise_gain is None else list(noise_gain),
        "record_command": record_command(backend=backend, protocol=protocol, capsules=capsule_ids, shakes=shakes,
                                         handovers=handovers, seed=seed, noise_gain=noise_gain),
    }, is_planned={e.clip_id(i) for e in episodes for i in range(len(e.commands))}.__contains__)
    todo = [e for e in episodes if any(e.clip_id(i) not in writer.done for i in range(len(e.commands)))]
    jobs = [(backend, options, e, seed, clip_s, noise_gain) for e in todo]
    bar = tqdm(total=sum(len(e.commands) for e in todo), desc="recording", unit="clip", disable=not progress)
    finished = ordered_map(_run_episode, jobs, workers=workers, executor=executor, address=ray_address)
    for episode, (clips, noise_fields) in zip(todo, finished, strict=True):
        capsule = get_capsule(episode.capsule_id)
        for i, audio in clips:
            clip_id = episode.clip_id(i)
            if clip_id not in writer.done:
                command = episode.commands[i]
                writer.add(audio, settings.sample_rate, clip_id=clip_id, capsule_id=capsule.id,
                           material=capsule.material, weight_g=capsule.weight_g, handover=episode.handover,
                           shake_index=i, angle_deg=command.angle_deg, frequency_hz=command.frequency_hz,
                           backend=backend, group=episode.group, **noise_fields)
            bar.update()
        if stop is not None and stop.is_set():
            break
    bar.close()
    _BACKEND.close()
    _BACKEND = None
    return Path(out)


def record_command(*, backend: str, protocol: str, capsules: Sequence[str], shakes: int | None, handovers: int,
                   seed: int, noise_gain: tuple[float, float] | None = None) -> str:
    """The command line that records these clips again (``dataset.json``'s ``record_command``; the robot's cannot
    be made again, only recorded anew)."""
    every = [c.id for c in CAPSULES]
    parts = ["python -m nico_shake_env.record", f"--backend {backend}", f"--protocol {protocol}",
             *([] if list(capsules) == every else [f"--capsules {','.join(capsules)}"]),
             *([] if shakes is None else [f"--shakes {shakes}"]), f"--handovers {handovers}", f"--seed {seed}",
             *([] if noise_gain is None else [f"--noise-gain {noise_gain[0]:g} {noise_gain[1]:g}"]), "--out DIR"]
    return " ".join(parts)


def _movement_counts(commands: Sequence[ShakeCommand]) -> dict[str, int]:
    """What one hand-over holds: clips per movement, keyed ``"<angle>deg-<frequency>Hz"``."""
    counts: dict[str, int] = {}
    for c in commands:
        counts[c.movement] = counts.get(c.movement, 0) + 1
    return counts


def _capsule_list(text: str) -> list[str]:
    """``--capsules``: comma-separated capsule ids, none empty (omit the option for all 30)."""
    ids = [c.strip() for c in text.split(",")]
    if not all(ids):
        raise ValueError(f"--capsules must be comma-separated capsule ids, none empty (omit it for all "
                         f"{len(CAPSULES)}), got {text!r}")
    return ids


def _check_audio_file(path: Path) -> None:
    """``--audio-file``: a readable audio file, refused naming it."""
    import soundfile as sf

    if not path.is_file():
        raise ValueError(f"--audio-file {path}: {'not a file' if path.exists() else 'no such file'}")
    try:
        sf.info(str(path))
    except (OSError, RuntimeError, sf.LibsndfileError) as e:
        raise ValueError(f"--audio-file {path}: not readable audio ({e})") from None


@refuses_bad_input
def main(argv: list[str] | None = None) -> Path:
    parser = ArgumentParser(description="Record a dataset of shakes from a backend.")
    parser.add_argument("--out", type=Path, required=True)
    parser.add_argument("--backend", default="sim", choices=BACKENDS)
    parser.add_argument("--protocol", default="paper", choices=("paper", "grid"))
    parser.add_argument("--capsules", default=None, help="comma-separated capsule ids (default: all 30)")
    parser.add_argument("--shakes", type=int, default=None, help="per capsule and hand-over")
    parser.add_argument("--handovers", type=int, default=2)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--workers", type=int, default=1, help="hand-overs recorded at once")
    parser.add_argument("--executor", default="local", choices=EXECUTORS,
                        help="local processes, or Ray tasks (pip install 'nico-shake[scale]')")
    parser.add_argument("--ray-address", default=None, help="a running Ray cluster (default: start Ray here)")
    parser.add_argument("--noise-gain", type=float, nargs=2, default=None, metavar=("LOW", "HIGH"),
                        help="each hand-over in a room of its own: external noise at a gain drawn from [LOW, HIGH] "
                             "mixed into its clips (the paper's mixing), stored per row with the room's level")
    parser.add_argument("--no-progress", action="store_true")
    parser.add_argument("--dummy-io", action="store_true", help="nico: the dry run, pypot's dummy controller")
    parser.add_argument("--audio-file", type=Path, default=None, help="nico: ears fed from this file (dry run)")
    parser.add_argument("--operator", default="console", choices=("console", "none"),
                        help="nico: who is asked to hand each capsule over (none: nobody, for the dry run)")
    args = parser.parse_args(argv)
    capsules = None if args.capsules is None else _capsule_list(args.capsules)
    options = {}
    if args.backend == "nico":
        if args.audio_file is not None:
            _check_audio_file(args.audio_file)
        options = {"dummy_io": args.dummy_io, "audio_file": args.audio_file, "operator": args.operator}
    elif args.dummy_io or args.audio_file or args.operator != "console":
        parser.error("--dummy-io, --audio-file and --operator are for --backend nico")
    out = record(args.out, backend=args.backend, protocol=args.protocol,
                 capsules=capsules, shakes=args.shakes,
                 handovers=args.handovers, seed=args.seed, workers=args.workers, progress=not args.no_progress,
                 backend_options=options, executor=args.executor, ray_address=args.ray_address,
                 noise_gain=args.noise_gain)
    print(f"dataset in {out}")
    return out


if __name__ == "__main__":
    main()
