"""Shake embeddings of replayed clips: computed once per sensing core, shared in memory, kept beside the dataset.

A replayed clip without mixed-in noise sounds the same every time, so its shake embedding under one core's
weights is computed once (:meth:`classifiers.SensingCore.encode`, about 12 ms a clip: reading the FLAC, MFCCs,
the GRU) and shared by every env of the process. :func:`store` also reads and :func:`save` writes them to the
dataset's checked cache file (:mod:`nico_shake_env.dataset.embeddings_file`), so the next process (the benchmark
after training, every agent of a sweep) starts with them; a dataset without audio is replayed from that file
alone. Its name and sidecar carry the weights' and the manifest's sha256: other weights or a dataset grown or
re-recorded in the same folder never read another's embeddings. :func:`fill` computes a whole dataset's on
several processes at once (the data plan's, right after recording them).
"""

from __future__ import annotations

import json
import warnings
from pathlib import Path

import numpy as np
import torch

from classifiers import SensingCore
from classifiers.checkpoint import weights_sha256

from ..dataset import Dataset, open_dataset
from ..dataset.embeddings_file import cache_file, read_embeddings, sidecar, write_embeddings
from ..parallel import ordered_map

__all__ = ["clip_key", "core_settings", "fill", "missing", "save", "store", "weights_key"]

_STORES: dict[str, dict[str, torch.Tensor]] = {}  # weights sha256 -> clip key -> embedding (E,)
_SETTINGS: dict[str, dict] = {}  # weights sha256 -> the core settings its embeddings in _STORES were made with
_ON_DISK: dict[Path, int] = {}  # cache file -> how many embeddings it holds (read or written by this process)


def weights_key(core) -> str:
    """The sha256 of a sensing core's weights (its checkpoint's ``weights_sha256``): cores copied from one checkpoint
    share their clips' embeddings."""
    return weights_sha256(core.model.state_dict())


def core_settings(core) -> dict:
    """What a core's embeddings depend on besides its weights, as plain JSON data: its feature settings and its
    embedding size (kept in the cache's sidecar)."""
    return json.loads(json.dumps({"features": core.features.to_dict(), "dim": int(core.model.config["embedding"])}))


def clip_key(dataset: Dataset, clip_id: str) -> str:
    """How the replay backend names a clip: ``<manifest sha256[:16]>/<clip_id>``."""
    return f"{dataset.manifest_sha256[:16]}/{clip_id}"


def store(weights: str, dataset: Dataset | None = None, *, settings: dict | None = None) -> dict:
    """The process's embeddings of ``weights`` by clip key (:func:`clip_key`), with a dataset's checked cache file
    read into it the first time it is asked for. ``settings`` (:func:`core_settings`) are checked against the
    sidecar's, and against those of the cores with these weights the process has heard with."""
    if settings is not None and _SETTINGS.setdefault(weights, settings) != settings:
        raise ValueError(f"two sensing cores with the weights {weights[:16]} but other settings in one process "
                         f"({_SETTINGS[weights]} and {settings}): their shake embeddings would mix; use one of them")
    embeddings = _STORES.setdefault(weights, {})
    if dataset is not None:
        sha = dataset.manifest_sha256
        path = cache_file(dataset.root, weights, sha)
        if path not in _ON_DISK and path.is_file():
            ids, vectors = read_embeddings(path, manifest_sha256=sha, clips={r.clip_id for r in dataset.rows},
                                           weights=weights, core=settings)
            for clip_id, vector in zip(ids.tolist(), vectors, strict=True):
                embeddings.setdefault(clip_key(dataset, clip_id), torch.from_numpy(vector))
            _ON_DISK[path] = len(ids)
    return embeddings


def missing(weights: str, dataset: Dataset, *, settings: dict | None = None) -> list[int]:
    """The rows of ``dataset`` whose embeddings under ``weights`` this process does not hold."""
    known = store(weights, dataset, settings=settings)
    return [i for i, row in enumerate(dataset.rows) if clip_key(dataset, row.clip_id) not in known]


def save(weights: str, dataset: Dataset, *, settings: dict | None = None) -> None:
    """Write the process's embeddings of a dataset's clips to its cache file, if it holds more than the file.

    A folder that cannot be written (a read-only dataset), or a cache there of a core with these weights but other
    settings, only warns: nothing is overwritten."""
    prefix = dataset.manifest_sha256[:16] + "/"
    mine = {k[len(prefix):]: v for k, v in _STORES.get(weights, {}).items() if k.startswith(prefix)}
    path = cache_file(dataset.root, weights, dataset.manifest_sha256)
    if len(mine) <= _ON_DISK.get(path, 0):
        return
    settings = settings or _SETTINGS.get(weights)
    if path.is_file() and (theirs := sidecar(path).get("core")) is not None and theirs != settings:
        warnings.warn(f"shake embeddings not kept in {path}: it holds those of a core with other settings "
                      f"({theirs})", stacklevel=2)
        return
    ids = sorted(mine)
    try:
        write_embeddings(path, ids, np.stack([mine[i].numpy() for i in ids]), weights=weights,
                         manifest_sha256=dataset.manifest_sha256, core=settings)
    except OSError as exc:
        warnings.warn(f"shake embeddings not kept in {path}: {exc}", stacklevel=2)
        return
    _ON_DISK[path] = len(ids)


def fill(dataset_root: str | Path, *, workers: int = 2, sensing: str | Path | None = None) -> Path:
    """Compute a core's embeddings (``sensing``: a checkpoint; None: the shipped core) of every clip of a dataset
    not yet in its cache file, on ``workers`` processes, and keep them there; returns the cache file. The same as
    an env would compute one by one."""
    dataset = open_dataset(dataset_root)
    core = _load(sensing)
    weights, settings = weights_key(core), core_settings(core)
    known = store(weights, dataset, settings=settings)
    todo = missing(weights, dataset, settings=settings)
    chunks = [(str(dataset.root), part, sensing) for part in np.array_split(todo, max(workers, 1)) if len(part)]
    for part, vectors in zip((p for _, p, _ in chunks), ordered_map(_encode, chunks, workers=workers), strict=True):
        for i, vector in zip(part, vectors, strict=True):
            known[clip_key(dataset, dataset.rows[i].clip_id)] = torch.from_numpy(vector)
    save(weights, dataset, settings=settings)
    return cache_file(dataset.root, weights, dataset.manifest_sha256)


def _load(sensing: str | Path | None):
    """The core of a checkpoint, or the shipped one."""
    return SensingCore.load_default() if sensing is None else SensingCore.load(sensing)


def _encode(job: tuple[str, np.ndarray, str | Path | None]) -> np.ndarray:
    """A worker's part of :func:`fill`: a core's embeddings (n, E) of the dataset's rows ``job[1]``."""
    torch.set_num_threads(1)
    root, rows, sensing = job
    core, dataset = _load(sensing), open_dataset(root)
    return np.stack([core.encode(dataset.audio(int(i)), dataset.sample_rate).numpy() for i in rows])
