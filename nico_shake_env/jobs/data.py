"""The canonical datasets: the recordings everybody trains, tunes and benchmarks on, shipped without audio.

Simulated contacts diverge across CPUs (floating point in a chaotic system), so two machines record two different
benchmarks. The canonical datasets were recorded once, on the CPU ``recordings/canonical/index.json`` names, and
ship in the repository and the wheel (:func:`nico_shake_env.package_data.canonical_path`) as their manifests,
``dataset.json`` and the task's sensing core's shake embeddings, which replay without audio. Every split has
recording seeds of its own, and none is the sensing core's (:data:`SENSING_DATA_SEED`)::

    python -m nico_shake_env.jobs.data --out DIR [--task NicoShake-v1] [--parts data/parts]
                                       [--splits agent-train,validation,benchmark] [--workers 2]

records each split's parts with audio under ``--parts`` (resumable; byte-identical on one machine), computes the
task's core's embeddings of their clips, and writes each split as the canonical ones are written, into a missing
or empty ``DIR/<task>/<split>/``, and ``DIR/index.json``. :data:`TASKS` holds each task's splits:
``NicoShakeNoisyRoom-v0``'s are recorded with ``--noise-gain 0 0.2`` (a room of its own per hand-over) and ship
its own core's embeddings. The repository's were made with ``--out
recordings/canonical``; a split of several parts joins their hand-overs (the second part's first hand-over follows
the first part's last).
"""

from __future__ import annotations

import json
import os
import platform
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from classifiers.sensing import NOISY_ROOM_CHECKPOINT

from .. import DEFAULT_ENV_ID, SIM_VERSION
from ..cli import ArgumentParser, at_least, refuses_bad_input
from ..dataset import open_dataset
from ..dataset.embeddings_file import cache_file, read_embeddings, write_embeddings
from ..dataset.format import sha256_of
from ..dataset.writer import write_manifest
from ..envs.conditions import NOISY_ROOM_GAINS
from ..package_data import CANONICAL_INDEX, canonical_path
from ..record import Episode, record

__all__ = ["GRID_SHAKES", "SENSING_DATA_SEED", "SPLITS", "TASK", "TASKS", "TASK_COST", "Part", "Split",
           "Task", "build", "data_path", "data_sensing", "main", "write_index"]

TASK = DEFAULT_ENV_ID  # the quiet task, whose data these are
TASK_COST = 0.05  # the env's default shaking cost per second: the task every policy is trained and measured at
SENSING_DATA_SEED = 1  # the shipped sensing core's clips: python -m classifiers.train_default (see its docstring)
GRID_SHAKES = 72  # per hand-over: 8 of each of the grid's 9 movements, the whole 8-shake budget at any one


@dataclass(frozen=True)
class Part:
    """One recording of a split: ``handovers`` grid-protocol hand-overs of every capsule from ``seed``, each in a room
    of its own with ``noise_gain`` (low, high)."""

    seed: int
    handovers: int
    noise_gain: tuple[float, float] | None = None

    def folder(self, split: str) -> str:
        rooms = "" if self.noise_gain is None else f"-g{self.noise_gain[0]:g}-{self.noise_gain[1]:g}"
        return f"{split}-s{self.seed}{rooms}"

    def command(self, out: str = "DIR") -> str:
        """The command that records it (with audio)."""
        rooms = "" if self.noise_gain is None else f" --noise-gain {self.noise_gain[0]:g} {self.noise_gain[1]:g}"
        return (f"python -m nico_shake_env.record --out {out} --protocol grid --shakes {GRID_SHAKES} "
                f"--handovers {self.handovers} --seed {self.seed}{rooms} --workers 2")


@dataclass(frozen=True)
class Split:
    name: str
    parts: tuple[Part, ...]
    why: str

    @property
    def handovers(self) -> int:
        return sum(p.handovers for p in self.parts)


SPLITS = {s.name: s for s in (
    Split("agent-train", (Part(22, 4),), "the agent's training data, where the rules are chosen"),
    Split("validation", (Part(30, 4),), "where hyperparameters are chosen; nothing is reported on it"),
    Split("benchmark", (Part(13, 4), Part(14, 4)),
          "the benchmark every figure is measured on: 8 hand-overs of every capsule over 2 recording seeds"),
)}


@dataclass(frozen=True)
class Task:
    """A task's canonical data: its splits, the sensing core whose embeddings they ship (a checkpoint; None: the
    shipped default) and the folder of that core's reports (``classifiers.report``'s: ``calibration/``, its
    calibration per gain band on held-out hand-overs, and ``fig4-<core>-core/``, each core as the paper's Fig. 4)."""

    name: str
    splits: dict[str, Split]
    sensing: str | None = None
    core_reports: str | None = None


TASKS = {t.name: t for t in (
    Task(TASK, SPLITS),
    Task("NicoShakeNoisyRoom-v0", {s.name: s for s in (
        Split("agent-train", (Part(22, 4, NOISY_ROOM_GAINS),), SPLITS["agent-train"].why),
        Split("validation", (Part(30, 4, NOISY_ROOM_GAINS),), SPLITS["validation"].why),
        Split("benchmark", (Part(43, 4, NOISY_ROOM_GAINS), Part(44, 4, NOISY_ROOM_GAINS)), SPLITS["benchmark"].why),
    )}, str(NOISY_ROOM_CHECKPOINT), "results/noisy-room"),
)}


def data_path(task: str, split: str) -> Path:
    """The canonical dataset ``split`` that the env id ``task`` plays: its own, or another task's
    (its class's ``canonical_task``: NicoShakeHurried-v0 replays NicoShake-v1's)."""
    from ..envs import env_class

    return canonical_path(env_class(task).canonical_task, split)


def data_sensing(task: str) -> str | None:
    """The core whose embeddings the canonical data ``task`` plays ship (a checkpoint; None: the shipped core)."""
    from ..envs import env_class

    return TASKS[env_class(task).canonical_task].sensing


def record_part(part: Part, folder: Path, *, workers: int, capsules: list[str] | None = None,
                sensing: str | None = None) -> Path:
    """Record (or resume) ``part`` into ``folder`` (of ``capsules`` only, if given) and compute a core's embeddings
    of its clips (``sensing``: its checkpoint; None: the shipped core)."""
    from ..envs import embeddings

    record(folder, protocol="grid", shakes=GRID_SHAKES, handovers=part.handovers, seed=part.seed, workers=workers,
           capsules=capsules, noise_gain=part.noise_gain)
    embeddings.fill(folder, workers=workers, sensing=sensing)
    return folder


def build(split: Split, parts: list[Path], out: Path, sensing: str | None = None) -> Path:
    """Write ``split`` from its recorded ``parts`` into ``out`` (missing or empty): their rows, hand-overs numbered
    on from part to part, and their clips' shake embeddings under a core (``sensing``: its checkpoint; None: the
    shipped core), without audio.

    Written into a sibling folder and renamed, so a failure leaves no partial dataset."""
    from ..envs.embeddings import core_settings, weights_key

    if out.exists() and (not out.is_dir() or any(out.iterdir())):
        raise ValueError(f"{out}: exists and is not an empty folder; canonical data are written only into a new one")
    core = _core(sensing)
    weights, settings = weights_key(core), core_settings(core)
    rows, ids, vectors, info, offset = [], [], [], None, 0
    for part, path in zip(split.parts, parts, strict=True):
        data = open_dataset(path)
        held = tuple(data.info.get(k) for k in ("seed", "handovers", "shakes", "noise_gain"))
        rooms = None if part.noise_gain is None else list(part.noise_gain)
        if held != (part.seed, part.handovers, GRID_SHAKES, rooms) or data.sim_version != SIM_VERSION:
            raise ValueError(f"{path}: not {split.name}'s part {part} of simulator {SIM_VERSION} "
                             f"(it holds seed {data.info.get('seed')}, {data.info.get('handovers')} hand-overs, "
                             f"noise gains {data.info.get('noise_gain')}, simulator {data.sim_version})")
        have, got = read_embeddings(cache_file(path, weights, data.manifest_sha256), weights=weights, core=settings,
                                    manifest_sha256=data.manifest_sha256, clips=[r.clip_id for r in data.rows])
        by_id = dict(zip(have.tolist(), got, strict=True))
        for row in data.rows:
            episode = Episode(row.capsule_id, row.handover + offset, ())  # named as the recorder names its clips
            clip_id = episode.clip_id(row.shake_index)
            rows.append(replace(row, clip_id=clip_id, handover=episode.handover, group=episode.group,
                                file=f"audio/{clip_id}.{data.info['audio_format']}"))
            ids.append(clip_id)
            vectors.append(by_id[row.clip_id])
        info = info or dict(data.info)
        offset += part.handovers
    info.update(audio="absent", handovers=split.handovers,
                seed=split.parts[0].seed if len(split.parts) == 1 else [p.seed for p in split.parts],
                parts=[{"seed": p.seed, "handovers": p.handovers, "record_command": p.command()} for p in split.parts],
                record_command=f"python -m nico_shake_env.jobs.data --task {out.parent.name} --splits {split.name} "
                               "--out DIR --parts PARTS (records its parts with audio under PARTS)", recorded_on=cpu())
    tmp = out.with_name(f".{out.name}.tmp")
    if tmp.exists():
        raise ValueError(f"{tmp} exists (a failed build's, or yours): remove it, then build again")
    tmp.mkdir(parents=True)
    (tmp / "dataset.json").write_text(json.dumps(info, indent=2, sort_keys=True) + "\n")
    write_manifest(tmp / "manifest.csv", rows)
    sha = sha256_of(tmp / "manifest.csv")
    write_embeddings(cache_file(tmp, weights, sha), ids, np.stack(vectors).astype(np.float32), weights=weights,
                     manifest_sha256=sha, core=settings)
    if out.exists():
        out.rmdir()  # empty, checked above
    out.parent.mkdir(parents=True, exist_ok=True)
    os.replace(tmp, out)
    return out


def cpu() -> str:
    """The CPU this process runs on, as ``/proc/cpuinfo`` names it (else the platform's name)."""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return f"{line.split(':', 1)[1].strip()} ({platform.machine()})"
    except OSError:
        pass
    return platform.processor() or platform.machine()


def _core(sensing: str | None):
    """The core of a checkpoint, or the shipped one."""
    from classifiers import SensingCore

    return SensingCore.load_default() if sensing is None else SensingCore.load(sensing)


def write_index(root: Path) -> Path:
    """``root/index.json``: per canonical dataset under ``root``, its task, split, seeds, hand-overs, clips, record
    commands, the CPU it was recorded on, simulator and core, and the sha256 of every file."""
    from ..envs.embeddings import weights_key

    entries = []
    for info_file in sorted(root.glob("*/*/dataset.json")):
        folder = info_file.parent
        data = open_dataset(folder)
        task = TASKS.get(folder.parent.name, TASKS[TASK])
        core = _core(task.sensing)
        entries.append({
            "task": folder.parent.name, "split": folder.name, "path": folder.relative_to(root).as_posix(),
            "why": task.splits[folder.name].why if folder.name in task.splits else None,
            "seeds": [p["seed"] for p in data.info["parts"]], "handovers": data.info["handovers"],
            "clips": len(data), "record_command": data.info["record_command"],
            "parts": data.info["parts"], "recorded_on": data.info["recorded_on"], "sim_version": data.sim_version,
            "core": {"id": core.fingerprint["id"], "weights_sha256": weights_key(core)},
            "manifest_sha256": data.manifest_sha256,
            "files": {p.relative_to(folder).as_posix(): sha256_of(p) for p in sorted(folder.rglob("*")) if p.is_file()},
        })
    path = root / CANONICAL_INDEX
    path.write_text(json.dumps({"datasets": entries}, indent=2) + "\n")
    return path


@refuses_bad_input
def main(argv: list[str] | None = None) -> list[Path]:
    parser = ArgumentParser(prog="python -m nico_shake_env.jobs.data", description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, required=True,
                        help="where DIR/<task>/<split>/ and DIR/index.json are written (the repository's: "
                             "recordings/canonical)")
    parser.add_argument("--parts", type=Path, default=Path("data/parts"),
                        help="where the splits' parts are recorded with audio (default: %(default)s)")
    parser.add_argument("--task", default=TASK, choices=list(TASKS), help="whose data (default: %(default)s)")
    parser.add_argument("--splits", default=None,
                        help=f"comma-separated (default: all of the task's, {','.join(SPLITS)})")
    parser.add_argument("--workers", type=int, default=2, help="hand-overs recorded at once (default: %(default)s)")
    parser.add_argument("--capsules", default=None,
                        help="comma-separated capsule ids: a trial run on a few (default: all, as the canonical data)")
    args = parser.parse_args(argv)
    at_least("--workers", args.workers)
    task = TASKS[args.task]
    names = args.splits.split(",") if args.splits else list(task.splits)
    if unknown := sorted(set(names) - set(task.splits)):
        parser.error(f"--splits: unknown splits {unknown}; the canonical data have {list(task.splits)}")
    for root, option in ((args.out, "--out"), (args.parts, "--parts")):
        if root.exists() and not root.is_dir():
            raise ValueError(f"{option} {root}: not a folder")
    made = []
    for name in names:
        split = task.splits[name]
        parts = [record_part(p, args.parts / p.folder(name), workers=args.workers, sensing=task.sensing,
                             capsules=args.capsules.split(",") if args.capsules else None) for p in split.parts]
        made.append(build(split, parts, args.out / task.name / name, task.sensing))
    print(f"wrote {', '.join(map(str, made))} and {write_index(args.out)}")
    return made


if __name__ == "__main__":
    main()
