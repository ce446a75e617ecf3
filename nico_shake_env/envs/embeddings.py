"""Shake embeddings of replayed clips: computed once per sensing core, shared in memory, kept beside the dataset.

A replayed clip without mixed-in noise sounds the same every time, so its shake embedding under one core's
weights is computed once (:meth:`classifiers.SensingCore.encode`, about 12 ms a clip: reading the FLAC, MFCCs,
the GRU) and shared by every env of the process. :func:`store` also reads and :func:`save` writes them to
``<dataset>/embeddings/<weights sha256[:16]>-<manifest sha256[:16]>.npz``, so the next process (the benchmark
after training, every agent of a sweep) starts with them. Both names are content hashes: other weights or a
dataset grown or re-recorded in the same folder never read another's embeddings. :func:`fill` computes a whole
dataset's on several processes at once (the data plan's, right after recording them).
"""

from __future__ import annotations

import hashlib
import os
import warnings
from pathlib import Path

import numpy as np
import torch

__all__ = ["cache_file", "fill", "save", "store", "weights_key"]

_STORES: dict[str, dict[str, torch.Tensor]] = {}  # weights sha256 -> clip key -> embedding (E,)
_ON_DISK: dict[Path, int] = {}  # cache file -> how many embeddings it holds (read or written by this process)


def weights_key(core) -> str:
    """The sha256 of a sensing core's weights: cores copied from one checkpoint share their clips' embeddings."""
    digest = hashlib.sha256()
    for tensor in core.model.state_dict().values():
        digest.update(tensor.detach().cpu().numpy().tobytes())
    return digest.hexdigest()


def cache_file(dataset_root: str | Path, weights: str, manifest_sha256: str) -> Path:
    """Where the embeddings of ``weights`` for a dataset of this manifest are kept."""
    return Path(dataset_root) / "embeddings" / f"{weights[:16]}-{manifest_sha256[:16]}.npz"


def store(weights: str, dataset_root: str | Path | None = None, manifest_sha256: str | None = None) -> dict:
    """The process's embeddings of ``weights`` by clip key (``<manifest sha256[:16]>/<clip_id>``, as the replay
    backend names its clips), with a dataset's cache file read into it the first time it is asked for."""
    embeddings = _STORES.setdefault(weights, {})
    if dataset_root is not None:
        path = cache_file(dataset_root, weights, manifest_sha256)
        if path not in _ON_DISK and path.is_file():
            with np.load(path) as saved:
                ids, vectors = saved["clip_ids"], saved["embeddings"]
            prefix = manifest_sha256[:16]
            for clip_id, vector in zip(ids, vectors, strict=True):
                embeddings.setdefault(f"{prefix}/{clip_id}", torch.from_numpy(vector))
            _ON_DISK[path] = len(ids)
    return embeddings


def save(weights: str, dataset_root: str | Path, manifest_sha256: str) -> None:
    """Write the process's embeddings of a dataset's clips to its cache file, if it holds more than the file.

    Written to a temporary file and renamed, so a process reading it never sees half a file and two writing
    it at once leave one whole. A folder that cannot be written (a read-only dataset) only warns."""
    prefix = manifest_sha256[:16] + "/"
    mine = {k[len(prefix):]: v for k, v in _STORES.get(weights, {}).items() if k.startswith(prefix)}
    path = cache_file(dataset_root, weights, manifest_sha256)
    if len(mine) <= _ON_DISK.get(path, 0):
        return
    ids = sorted(mine)
    tmp = path.with_name(f"{path.stem}.{os.getpid()}.tmp.npz")
    try:
        path.parent.mkdir(exist_ok=True)
        np.savez(tmp, clip_ids=np.array(ids), embeddings=np.stack([mine[i].numpy() for i in ids]))
        os.replace(tmp, path)
    except OSError as exc:
        warnings.warn(f"shake embeddings not kept in {path}: {exc}", stacklevel=2)
        return
    _ON_DISK[path] = len(ids)


def fill(dataset_root: str | Path, *, workers: int = 2, sensing: str | Path | None = None) -> Path:
    """Compute a core's embeddings (``sensing``: a checkpoint; None: the shipped core) of every clip of a dataset
    not yet in its cache file, on ``workers`` processes, and keep them there; returns the cache file. The same as
    an env would compute one by one."""
    from ..dataset import open_dataset
    from ..parallel import ordered_map

    dataset = open_dataset(dataset_root)
    weights, sha = weights_key(_load(sensing)), dataset.manifest_sha256
    known = store(weights, dataset.root, sha)
    missing = [i for i, row in enumerate(dataset.rows) if f"{sha[:16]}/{row.clip_id}" not in known]
    chunks = [(str(dataset.root), part, sensing) for part in np.array_split(missing, max(workers, 1)) if len(part)]
    for part, vectors in zip((p for _, p, _ in chunks), ordered_map(_encode, chunks, workers=workers), strict=True):
        for i, vector in zip(part, vectors, strict=True):
            known[f"{sha[:16]}/{dataset.rows[i].clip_id}"] = torch.from_numpy(vector)
    save(weights, dataset.root, sha)
    return cache_file(dataset.root, weights, sha)


def _load(sensing: str | Path | None):
    """The core of a checkpoint, or the shipped one."""
    from classifiers import SensingCore

    return SensingCore.load_default() if sensing is None else SensingCore.load(sensing)


def _encode(job: tuple[str, np.ndarray, str | Path | None]) -> np.ndarray:
    """A worker's part of :func:`fill`: a core's embeddings (n, E) of the dataset's rows ``job[1]``."""
    from ..dataset import open_dataset

    torch.set_num_threads(1)
    root, rows, sensing = job
    core, dataset = _load(sensing), open_dataset(root)
    return np.stack([core.encode(dataset.audio(int(i)), dataset.sample_rate).numpy() for i in rows])
