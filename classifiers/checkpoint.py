"""One checkpoint file: weights, feature settings, labels, architecture and a fingerprint of data + simulator.

Everything is saved as plain Python types and tensors, so it loads with ``torch.load(weights_only=True)``. The
weights carry their sha256 (``weights_sha256``): loading refuses damaged or non-finite weights, and every other
failure to read a file is a :class:`CheckpointError` naming the file (and the key).
"""

from __future__ import annotations

import hashlib
import warnings
from collections.abc import Mapping
from pathlib import Path

import torch
from torch import nn

from .features import FEATURE_CODE_VERSION, FeatureSettings
from .networks import build_network, network_kind

__all__ = [
    "CHECKPOINT_FORMAT",
    "CheckpointError",
    "CheckpointMismatchError",
    "CheckpointNotFoundError",
    "add_weights_sha256",
    "fingerprint",
    "load_checkpoint",
    "load_network",
    "save_checkpoint",
    "weights_sha256",
]

CHECKPOINT_FORMAT = 1
# what a checkpoint holds besides "format" and "weights_sha256" (optional: older checkpoints have none)
_FIELDS = {"kind": str, "config": dict, "state_dict": dict, "features": dict, "labels": list, "fingerprint": dict,
           "metrics": dict}


class CheckpointError(ValueError):
    """A file that is not a whole, sound checkpoint; the message names the file and, where there is one, the key."""


class CheckpointNotFoundError(CheckpointError, FileNotFoundError):
    """No checkpoint file at the path (nothing there, or a folder)."""


class CheckpointMismatchError(CheckpointError):
    """The checkpoint was trained on other features, labels or code than the caller's; ``field`` names it."""

    def __init__(self, field: str, saved, expected, path: str | Path | None = None) -> None:
        where = f" in {path}" if path is not None else ""
        super().__init__(f"checkpoint {field} differ{where}: saved {saved!r}, expected {expected!r}")
        self.field = field


def weights_sha256(state_dict: Mapping[str, torch.Tensor]) -> str:
    """The sha256 (hex) of a state dict's tensors' bytes, in its order: a checkpoint's ``weights_sha256``, and
    the key :func:`nico_shake_env.envs.embeddings.weights_key` names a core's shake embeddings by."""
    digest = hashlib.sha256()
    for tensor in state_dict.values():
        digest.update(tensor.detach().cpu().numpy().tobytes())
    return digest.hexdigest()


def fingerprint(data_sha256: str | None = None, sim: str | None = None) -> dict:
    """What the weights were trained on: ``{"sim_version", "data_sha256", "feature_code", "id"}``.

    ``data_sha256`` is the dataset manifest's sha256 (None when trained from clips made on the fly); ``sim``
    the simulator version of the training audio (None for robot or imported audio); ``id`` is a short hash
    of the rest, for logs.
    """
    fp = {"sim_version": sim, "data_sha256": data_sha256, "feature_code": FEATURE_CODE_VERSION}
    fp["id"] = hashlib.sha256(repr(sorted(fp.items())).encode()).hexdigest()[:16]
    return fp


def save_checkpoint(path: str | Path, model: nn.Module, features: FeatureSettings, labels: tuple[str, ...],
                    *, data_sha256: str | None = None, sim: str | None = None, metrics: dict | None = None) -> Path:
    """Write ``model`` with everything needed to rebuild and check it; returns the path."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    state_dict = {k: v.detach().cpu().clone() for k, v in model.state_dict().items()}
    payload = {
        "format": CHECKPOINT_FORMAT,
        "kind": network_kind(model),
        "config": dict(model.config),
        "state_dict": state_dict,
        "weights_sha256": weights_sha256(state_dict),
        "features": features.to_dict(),
        "labels": list(labels),
        "fingerprint": fingerprint(data_sha256, sim),
        "metrics": _plain(metrics or {}),
    }
    torch.save(payload, path)
    return path


def _plain(obj):
    """Metrics as plain types (numpy scalars and tuples would break ``weights_only`` loading)."""
    if isinstance(obj, dict):
        return {str(k): _plain(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_plain(v) for v in obj]
    if hasattr(obj, "item"):
        return obj.item()
    return obj


def load_checkpoint(path: str | Path, *, features: FeatureSettings | None = None,
                    labels: tuple[str, ...] | None = None, sim: str | None = None) -> dict:
    """Read a checkpoint (``weights_only=True``), check it is whole and sound, and against what the caller will
    feed it.

    Parameters
    ----------
    features : FeatureSettings, optional
        The caller's front end; any differing field raises :class:`CheckpointMismatchError` naming it.
    labels : tuple of str, optional
        The caller's label order (e.g. ``MATERIALS``).
    sim : str, optional
        The simulator version the caller expects.

    Returns
    -------
    dict with ``kind``, ``config``, ``state_dict``, ``weights_sha256`` (not in older checkpoints), ``features``
    (a :class:`FeatureSettings`), ``labels`` (tuple), ``fingerprint``, ``metrics`` and ``path`` (the file).

    Raises
    ------
    CheckpointError
        The file cannot be read, or misses a key or holds one of the wrong type, or its weights are damaged (their
        sha256 is not the saved one) or not finite; :class:`CheckpointNotFoundError` (also a
        ``FileNotFoundError``) when there is no file, :class:`CheckpointMismatchError` when it does not fit.
        A checkpoint saved without ``weights_sha256`` loads with a warning saying how to add it.
    """
    path = Path(path)
    payload = _read(path)
    if payload.get("format") != CHECKPOINT_FORMAT:
        raise CheckpointMismatchError("format", payload.get("format"), CHECKPOINT_FORMAT, path)
    _check_fields(path, payload)
    _check_weights(path, payload)
    try:
        saved_features = FeatureSettings.from_dict(payload["features"])
    except (TypeError, ValueError) as exc:
        raise CheckpointError(f"{path}: 'features' are not feature settings: {exc}") from exc
    payload.update(features=saved_features, labels=tuple(payload["labels"]), path=path)
    saved_fp = payload["fingerprint"]
    if saved_fp.get("feature_code") != FEATURE_CODE_VERSION:
        raise CheckpointMismatchError("feature_code", saved_fp.get("feature_code"), FEATURE_CODE_VERSION, path)
    if features is not None and saved_features != features:
        diff = saved_features.differences(features)
        raise CheckpointMismatchError(
            "features." + ",".join(diff), {k: getattr(saved_features, k) for k in diff},
            {k: getattr(features, k) for k in diff}, path)
    if labels is not None and payload["labels"] != tuple(labels):
        raise CheckpointMismatchError("labels", payload["labels"], tuple(labels), path)
    if sim is not None and saved_fp.get("sim_version") != sim:
        raise CheckpointMismatchError("fingerprint.sim_version", saved_fp.get("sim_version"), sim, path)
    return payload


def add_weights_sha256(path: str | Path) -> Path:
    """Give a checkpoint saved before checkpoints carried ``weights_sha256`` its weights' hash, all else (weights
    included, bit for bit) kept as it is; one that has it is left alone. Returns the path."""
    path = Path(path)
    payload = _read(path)
    _check_fields(path, payload)
    if "weights_sha256" not in payload:
        payload["weights_sha256"] = weights_sha256(payload["state_dict"])
        torch.save(payload, path)
    return path


def _read(path: Path) -> dict:
    """The payload of a checkpoint file, as saved; failing to read it (or it not being a dict) a CheckpointError."""
    if not path.is_file():
        raise CheckpointNotFoundError(f"no checkpoint at {path}")
    try:
        payload = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as exc:  # a bad file fails in many ways: EOFError, RuntimeError, UnpicklingError, KeyError...
        raise CheckpointError(f"{path} is not a readable checkpoint ({_why(exc)})") from exc
    if not isinstance(payload, dict):
        raise CheckpointError(f"{path} is not a checkpoint: it holds a {type(payload).__name__}, not a dict")
    return payload


def _why(exc: Exception) -> str:
    """Why ``torch.load`` failed: the error's type and first sentence (the unpickler's, where torch wraps it in
    advice)."""
    gist = str(exc).split("WeightsUnpickler error:")[-1].strip().split(". ")[0].split("\n")[0]
    return f"{type(exc).__name__}: {gist}" if gist else type(exc).__name__


def _check_fields(path: Path, payload: dict) -> None:
    """Every key of :data:`_FIELDS` there with its type, ``state_dict`` of tensors, ``labels`` of strings."""
    for key, kind in _FIELDS.items():
        if key not in payload:
            raise CheckpointError(f"{path} is not a whole checkpoint: it has no {key!r}")
        if not isinstance(payload[key], kind):
            raise CheckpointError(f"{path}: {key!r} is a {type(payload[key]).__name__}, not a {kind.__name__}")
    if not isinstance(payload.get("weights_sha256", ""), str):
        raise CheckpointError(f"{path}: 'weights_sha256' is a {type(payload['weights_sha256']).__name__}, not a str")
    for name, tensor in payload["state_dict"].items():
        if not isinstance(name, str) or not isinstance(tensor, torch.Tensor):
            raise CheckpointError(f"{path}: 'state_dict' must map names to tensors, it maps {name!r} to a "
                                  f"{type(tensor).__name__}")
    if bad := [label for label in payload["labels"] if not isinstance(label, str)]:
        raise CheckpointError(f"{path}: 'labels' must be strings, it holds {bad!r}")


def _check_weights(path: Path, payload: dict) -> None:
    """The weights are the ones saved (their sha256; a warning where none was saved) and all finite."""
    state_dict, saved = payload["state_dict"], payload.get("weights_sha256")
    if saved is None:
        warnings.warn(f"{path} carries no 'weights_sha256' (saved before checkpoints did), so damage to its weights "
                      "cannot be told; add it with `python -c \"from classifiers.checkpoint import add_weights_sha256; "
                      f"add_weights_sha256({str(path)!r})\"`", stacklevel=3)
    elif (actual := weights_sha256(state_dict)) != saved:
        raise CheckpointError(f"{path}: its weights are damaged: their sha256 is {actual[:16]}..., 'weights_sha256' "
                              f"saved with them {saved[:16]}...")
    if bad := [name for name, tensor in state_dict.items() if not torch.isfinite(tensor).all()]:
        raise CheckpointError(f"{path}: 'state_dict' tensors {bad} hold non-finite weights (nan or inf)")


def load_network(payload: dict) -> nn.Module:
    """The network of a checkpoint loaded by :func:`load_checkpoint`, weights in, in eval mode; a CheckpointError
    naming the file if its ``config`` or ``state_dict`` do not make its ``kind`` of network."""
    try:
        model = build_network(payload["kind"], payload["config"])
        model.load_state_dict(payload["state_dict"])
    except (KeyError, TypeError, ValueError, RuntimeError) as exc:
        raise CheckpointError(f"{payload['path']}: no {payload['kind']!r} network has this 'config' and "
                              f"'state_dict': {exc}") from exc
    return model.eval()
