"""The data plan: which simulated datasets the main job trains and benchmarks on, and recording them on first use.

The data stay apart: the shipped sensing core was trained on clips of seed :data:`SENSING_DATA_SEED`, the agent
trains on seed :data:`AGENT_DATA_SEED` and the benchmark plays seed :data:`BENCHMARK_DATA_SEED`. The datasets
live under a data root (default ``data/`` under the folder a job runs from)::

    python -m nico_shake_env.jobs.data [--root data] [--only agent-train,benchmark] [--workers 2]
"""

from __future__ import annotations

import multiprocessing
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

from .. import CAPSULES, SIM_VERSION
from ..cli import ArgumentParser, at_least, refuses_bad_input
from ..dataset import FORMAT_VERSION, recorded_sim_version
from ..dataset.format import read_info

__all__ = ["AGENT", "BENCHMARK", "DATA_ROOT", "DATASETS", "PlannedDataset", "SENSING_DATA_SEED", "ensure_dataset",
           "main", "recorded_meanwhile"]

DATA_ROOT = Path("data")  # relative to the folder a job runs from
SENSING_DATA_SEED = 1  # data/sensing-train: python -m classifiers.train_default (see its docstring)
AGENT_DATA_SEED = 22  # 2 while the agent had 2 hand-overs: a new seed, so no folder recorded before is taken for it
BENCHMARK_DATA_SEED = 3


GRID_SHAKES = 72  # per hand-over: 8 of each of the grid's 9 movements, the whole 8-shake budget at any one


@dataclass(frozen=True)
class PlannedDataset:
    """A grid-protocol dataset of the plan: :data:`GRID_SHAKES` shakes per hand-over."""

    name: str
    seed: int
    handovers: int
    why: str

    def path(self, root: str | Path = DATA_ROOT) -> Path:
        return Path(root) / self.name

    def command(self, root: str | Path = DATA_ROOT) -> str:
        """The command that records it by hand."""
        return (f"python -m nico_shake_env.record --out {self.path(root)} --protocol grid --shakes {GRID_SHAKES} "
                f"--handovers {self.handovers} --seed {self.seed} --workers 2")


# The agent learns which movement tells which material from its grasps: on 2 of each capsule it learnt their
# answers (its return there 0.07 above every rule's, on the benchmark 0.04 below the best rule's); on 4 that
# gap halves. The benchmark's 2 grasps are what the main job has time left to record.
AGENT = PlannedDataset("agent-train", AGENT_DATA_SEED, 4, "8640 clips: 4 recorded grasps of every capsule to train on")
BENCHMARK = PlannedDataset("benchmark", BENCHMARK_DATA_SEED, 2,
                           "4320 clips: 2 grasps of every capsule, the units the paired bootstrap resamples")
DATASETS = {d.name: d for d in (AGENT, BENCHMARK)}


def ensure_dataset(planned: PlannedDataset, root: str | Path = DATA_ROOT, *, workers: int = 2) -> Path:
    """Record ``planned`` under ``root`` from the simulator unless it is complete already (resumes a partial one).

    A folder recorded by another simulator version or protocol is moved aside (to ``<name>.old-<n>``, never
    deleted) and recorded again, so stale data never stop the main job. The recorder runs in a child process,
    so the process that trains or benchmarks on the replayed clips never loads the simulator (MuJoCo and the
    synthesis, about 70 MiB of its 1.5 GiB budget). Then the shipped core's embeddings of its clips are computed
    on ``workers`` processes and kept beside it (:func:`nico_shake_env.envs.embeddings.fill`), so the replay envs
    that train and benchmark on it never wait for an encoding.
    """
    from ..envs import embeddings  # here, not at import: the recorder child need not load the sensing core

    path = planned.path(root)
    if not _complete(path, planned):
        child = _recorder(planned, path, workers=workers)
        child.join()
        _check(child, path)
    embeddings.fill(path, workers=workers)
    return path


@contextmanager
def recorded_meanwhile(planned: PlannedDataset, root: str | Path = DATA_ROOT) -> Iterator[None]:
    """Record ``planned`` on one worker while the block runs, stopping after the hand-over being recorded when the
    block ends: training keeps one core of two busy, and the main job records the benchmark's data on the other.
    :func:`ensure_dataset` resumes the rest (and computes the embeddings) on both cores when it is asked for them."""
    path = planned.path(root)
    if _complete(path, planned):
        yield
        return
    stop = multiprocessing.get_context("spawn").Event()
    child = _recorder(planned, path, workers=1, stop=stop, progress=False)
    try:
        yield
    finally:
        stop.set()
        child.join()
    _check(child, path)


def _recorder(planned: PlannedDataset, path: Path, **kwargs) -> multiprocessing.Process:
    """A started child process that records (or resumes) ``planned`` into ``path``, a stale folder moved aside first
    (never deleted). The child, not this process, loads the simulator (MuJoCo and the synthesis)."""
    from ..record import record  # here, not at import: only the recorder child loads the simulator

    if (stale := _stale(path, planned)) is not None:
        aside = next(path.with_name(f"{path.name}.old-{n}") for n in range(1, 10_000)
                     if not path.with_name(f"{path.name}.old-{n}").exists())
        path.rename(aside)
        print(f"{path} was recorded {stale}: moved aside to {aside}, recording it again")
    child = multiprocessing.get_context("spawn").Process(
        target=record, args=(path,), kwargs={"protocol": "grid", "shakes": GRID_SHAKES, "handovers": planned.handovers,
                                             "seed": planned.seed, **kwargs}, name="nico-shake-recorder")
    child.start()
    return child


def _check(child: multiprocessing.Process, path: Path) -> None:
    if child.exitcode != 0:
        raise RuntimeError(f"recording {path} failed (exit code {child.exitcode}); the recorder's error is above")


def _complete(path: Path, planned: PlannedDataset) -> bool:
    """Whether ``path`` is ``planned``, recorded by this simulator, with every clip in its manifest: then no recorder
    is started (its process would load the simulator, about 4 s, to find nothing to do)."""
    manifest = path / "manifest.csv"
    if not manifest.is_file() or _stale(path, planned) is not None:
        return False
    with manifest.open() as f:
        clips = sum(1 for _ in f) - 1  # the header
    return clips >= len(CAPSULES) * planned.handovers * GRID_SHAKES


def _stale(path: Path, planned: PlannedDataset) -> str | None:
    """How the dataset at ``path`` differs from ``planned`` (format and simulator version, shakes, seed, hand-overs,
    the order of a hand-over's shakes), or None."""
    from ..record import plan_episodes

    meta = path / "dataset.json"
    if not meta.is_file():
        return None
    info = read_info(meta)
    if info.get("format_version") != FORMAT_VERSION:  # its embeddings, too, predate their sidecars
        return f"in dataset format version {info.get('format_version')}, not {FORMAT_VERSION}"
    if (recorded := recorded_sim_version(info)) != SIM_VERSION:
        return f"by simulator version {recorded}, not {SIM_VERSION}"
    if (info.get("shakes"), info.get("seed"), info.get("handovers")) != (GRID_SHAKES, planned.seed, planned.handovers):
        return (f"with {info.get('shakes')} shakes per hand-over, seed {info.get('seed')} and {info.get('handovers')} "
                "hand-overs")
    order = plan_episodes("grid", [CAPSULES[0].id], shakes=GRID_SHAKES, handovers=1)[0].order
    if info.get("handover_order") != order:  # the same seed plays other clips in another order
        return "in another order of the shakes within a hand-over"
    return None


@refuses_bad_input
def main(argv: list[str] | None = None) -> list[Path]:
    parser = ArgumentParser(prog="python -m nico_shake_env.jobs.data",
                            description="Record the main job's datasets.")
    parser.add_argument("--root", type=Path, default=DATA_ROOT, help="folder of the datasets (default: %(default)s)")
    parser.add_argument("--only", default=",".join(DATASETS), help="comma-separated (default: %(default)s)")
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args(argv)
    at_least("--workers", args.workers)
    if args.root.exists() and not args.root.is_dir():
        raise ValueError(f"--root {args.root}: not a folder; --root is the folder of the datasets")
    names = args.only.split(",")
    if unknown := sorted(set(names) - set(DATASETS)):
        parser.error(f"--only: unknown datasets {unknown}; the plan has {list(DATASETS)}")
    return [ensure_dataset(DATASETS[n], args.root, workers=args.workers) for n in names]


if __name__ == "__main__":
    main()
