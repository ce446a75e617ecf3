"""Shake embeddings kept beside a dataset, and the sidecar that vouches for them.

``<dataset>/embeddings/<weights sha256[:16]>-<manifest sha256[:16]>.npz`` holds ``clip_ids`` (n,) and
``embeddings`` (n, E), float32 or float16; ``<same stem>.json`` holds the npz's own sha256, the full sha256s
of the sensing core's weights and of the manifest it was computed from, and the ``core`` settings the vectors
also depend on (its feature settings and embedding size). A reader checks all three, that every
vector is finite and that every id is a clip of the manifest, so a cache that was changed, swapped or made for
other weights or clips is refused instead of standing in for audio.
"""

from __future__ import annotations

import hashlib
import io
import json
import os
import time
from collections.abc import Collection
from pathlib import Path

import numpy as np

from .format import DatasetError, inside, sha256_of

__all__ = ["cache_file", "cache_files", "read_embeddings", "sidecar", "sidecar_of", "write_embeddings"]

_RETRIES = 5  # a reader that meets a cache being replaced (new npz, old sidecar) reads it again


def cache_file(dataset_root: str | Path, weights: str, manifest_sha256: str) -> Path:
    """Where the embeddings of ``weights`` for a dataset of this manifest are kept; refused if that is outside the
    dataset folder (an ``embeddings`` link elsewhere)."""
    name = f"embeddings/{weights[:16]}-{manifest_sha256[:16]}.npz"
    inside(Path(dataset_root).resolve(), name, where=f"{dataset_root}: the embeddings cache")
    return Path(dataset_root) / name


def cache_files(dataset_root: str | Path, manifest_sha256: str) -> list[Path]:
    """The embeddings files of a dataset's manifest, any core's; refused where one lies outside the dataset folder
    (a link)."""
    folder = Path(dataset_root) / "embeddings"
    found = sorted(folder.glob(f"*-{manifest_sha256[:16]}.npz")) if folder.is_dir() else []
    root = Path(dataset_root).resolve()
    for path in found:
        inside(root, path.relative_to(dataset_root).as_posix(), where=f"{dataset_root}: the embeddings cache")
    return found


def sidecar_of(path: Path) -> Path:
    return path.with_suffix(".json")


def write_embeddings(path: Path, clip_ids: list[str], vectors: np.ndarray, *, weights: str,
                     manifest_sha256: str, core: dict | None = None) -> None:
    """Write ``vectors`` (n, E) of ``clip_ids`` and their sidecar (``core``: the settings besides the weights that
    made them), each to a temporary file and renamed (the npz first), so that no reader sees half a file."""
    path.parent.mkdir(exist_ok=True)
    tmp = path.with_name(f"{path.stem}.{os.getpid()}.tmp.npz")
    np.savez(tmp, clip_ids=np.array(clip_ids), embeddings=vectors)
    side = {"npz_sha256": sha256_of(tmp), "weights_sha256": weights, "manifest_sha256": manifest_sha256,
            "clips": len(clip_ids), "dim": int(vectors.shape[1]), "core": core}
    side_tmp = path.with_name(f"{path.stem}.{os.getpid()}.tmp.json")
    side_tmp.write_text(json.dumps(side, indent=2, sort_keys=True) + "\n")
    os.replace(tmp, path)
    os.replace(side_tmp, sidecar_of(path))


def read_embeddings(path: Path, *, manifest_sha256: str, clips: Collection[str], weights: str | None = None,
                    core: dict | None = None) -> tuple[np.ndarray, np.ndarray]:
    """The checked (clip_ids (n,), embeddings float32 (n, E)) of a cache file; ``weights`` and ``core`` None take
    the sidecar's word for whose they are (:meth:`Dataset.verify`)."""
    for attempt in range(_RETRIES):
        try:
            return _read(path, manifest_sha256, clips, weights, core)
        except _Replaced:
            time.sleep(0.05 * (attempt + 1))
    raise DatasetError(f"{path}: sha256 does not match its sidecar {sidecar_of(path).name} (changed or damaged); "
                       "delete both to compute the embeddings again")


class _Replaced(Exception):
    """The npz and its sidecar disagree: damaged, or being replaced right now."""


def sidecar(path: Path) -> dict:
    """The sidecar of a cache file, checked to be a JSON object; an error names it."""
    side_path = sidecar_of(path)
    if not side_path.is_file():
        raise DatasetError(f"{path}: no sidecar {side_path.name} vouches for it (made by another program or an "
                           "older version); delete it to compute the embeddings again")
    try:
        side = json.loads(side_path.read_bytes().decode("utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise DatasetError(f"{side_path}: not a sidecar of shake embeddings ({exc!r})") from None
    if not isinstance(side, dict):
        raise DatasetError(f"{side_path}: not a sidecar of shake embeddings (a JSON {type(side).__name__})")
    return side


def _read(path: Path, manifest_sha256: str, clips: Collection[str], weights: str | None, core: dict | None):
    side = sidecar(path)
    expected = {"weights_sha256": weights or side.get("weights_sha256"), "manifest_sha256": manifest_sha256}
    if core is not None and side.get("core") is not None:  # sidecars of the first format 2 sets hold no core
        expected["core"] = core
    for key, value in expected.items():
        if side.get(key) != value:
            raise DatasetError(f"{sidecar_of(path)}: field {key!r} is {side.get(key)!r}, the cache's name and this "
                               f"dataset and core say {value!r}")
    try:
        data = path.read_bytes()
    except OSError as exc:
        raise DatasetError(f"{path}: cannot read the embeddings file ({exc})") from None
    if hashlib.sha256(data).hexdigest() != side.get("npz_sha256"):
        raise _Replaced
    try:
        with np.load(io.BytesIO(data), allow_pickle=False) as saved:
            ids, vectors = saved["clip_ids"], saved["embeddings"]
    except (ValueError, KeyError, OSError) as exc:
        raise DatasetError(f"{path}: not an embeddings file ({exc})") from None
    if ids.ndim != 1 or vectors.ndim != 2 or len(ids) != len(vectors) or vectors.dtype not in (np.float16, np.float32):
        raise DatasetError(f"{path}: clip_ids {ids.shape} and embeddings {vectors.shape} {vectors.dtype} do not "
                           "make one float16 or float32 vector per clip")
    if vectors.shape[1] != side.get("dim") or (core is not None and vectors.shape[1] != core.get("dim")):
        raise DatasetError(f"{path}: embeddings of size {vectors.shape[1]}, its sidecar says {side.get('dim')!r}"
                           + ("" if core is None else f" and the core makes {core.get('dim')!r}"))
    vectors = vectors.astype(np.float32)
    if not np.isfinite(vectors).all():
        bad = ids[~np.isfinite(vectors).all(axis=1)]
        raise DatasetError(f"{path}: NaN or inf embeddings of clips {list(bad[:10])}")
    if unknown := sorted(set(ids.tolist()) - set(clips))[:10]:
        raise DatasetError(f"{path}: clips {unknown} are not in the manifest")
    if len(set(ids.tolist())) != len(ids):
        raise DatasetError(f"{path}: a clip_id appears twice")
    return ids, vectors
