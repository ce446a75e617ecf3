"""One checkpoint file: weights, feature settings, labels, architecture and a fingerprint of data + simulator.

Everything is saved as plain Python types and tensors, so it loads with ``torch.load(weights_only=True)``.
"""

from __future__ import annotations

import hashlib
from pathlib import Path

import torch
from torch import nn

from .features import FEATURE_CODE_VERSION, FeatureSettings
from .networks import build_network, network_kind

__all__ = [
    "CHECKPOINT_FORMAT",
    "CheckpointMismatchError",
    "fingerprint",
    "load_checkpoint",
    "load_network",
    "save_checkpoint",
]

CHECKPOINT_FORMAT = 1


class CheckpointMismatchError(ValueError):
    """The checkpoint was trained on other features, labels or code than the caller's; ``field`` names it."""

    def __init__(self, field: str, saved, expected) -> None:
        super().__init__(f"checkpoint {field} differ: saved {saved!r}, expected {expected!r}")
        self.field = field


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
    payload = {
        "format": CHECKPOINT_FORMAT,
        "kind": network_kind(model),
        "config": dict(model.config),
        "state_dict": {k: v.detach().cpu().clone() for k, v in model.state_dict().items()},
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
    """Read a checkpoint (``weights_only=True``) and check it against what the caller will feed it.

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
    dict with ``kind``, ``config``, ``state_dict``, ``features`` (a :class:`FeatureSettings`), ``labels``
    (tuple), ``fingerprint``, ``metrics``.
    """
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"no checkpoint at {path}")
    payload = torch.load(path, map_location="cpu", weights_only=True)
    if payload.get("format") != CHECKPOINT_FORMAT:
        raise CheckpointMismatchError("format", payload.get("format"), CHECKPOINT_FORMAT)
    saved_features = FeatureSettings.from_dict(payload["features"])
    payload["features"] = saved_features
    payload["labels"] = tuple(payload["labels"])
    if payload["fingerprint"].get("feature_code") != FEATURE_CODE_VERSION:
        raise CheckpointMismatchError("feature_code", payload["fingerprint"].get("feature_code"),
                                      FEATURE_CODE_VERSION)
    if features is not None and saved_features != features:
        diff = saved_features.differences(features)
        raise CheckpointMismatchError(
            "features." + ",".join(diff), {k: getattr(saved_features, k) for k in diff},
            {k: getattr(features, k) for k in diff})
    if labels is not None and payload["labels"] != tuple(labels):
        raise CheckpointMismatchError("labels", payload["labels"], tuple(labels))
    if sim is not None and payload["fingerprint"].get("sim_version") != sim:
        raise CheckpointMismatchError("fingerprint.sim_version", payload["fingerprint"].get("sim_version"), sim)
    return payload


def load_network(payload: dict) -> nn.Module:
    """The network of a loaded checkpoint, weights in, in eval mode."""
    model = build_network(payload["kind"], payload["config"])
    model.load_state_dict(payload["state_dict"])
    return model.eval()
