"""Recurrent networks over MFCC frames: the paper's two, a shared trunk, and the streaming core for the env.

Shapes: ``B`` batch, ``T`` frames, ``F`` features, ``S`` shakes. Variable length enters as ``lengths``
(frames per clip, int64 (B,)); padded frames are never read (packed sequences). Every network standardises
its input with buffers fitted on training features (:meth:`Standardizer.fit`), and the weight heads work in
standardised grams internally but return grams.
"""

from __future__ import annotations

import math

import torch
from torch import nn
from torch.nn.utils.rnn import pack_padded_sequence, pad_packed_sequence

__all__ = [
    "CELLS",
    "PaperMaterialNet",
    "PaperNet",
    "PaperWeightNet",
    "SharedTrunkNet",
    "Standardizer",
    "StreamingNet",
    "build_network",
    "gaussian_nll",
    "with_new_heads",
]

CELLS = {"gru": nn.GRU, "lstm": nn.LSTM, "rnn": nn.RNN}
LOG_STD_RANGE = (-5.0, 3.0)  # of the standardised weight: clamps the Gaussian head's std


class Standardizer(nn.Module):
    """``(x - mean) / std`` per feature with buffers (F,), fitted once on training frames."""

    def __init__(self, n_features: int) -> None:
        super().__init__()
        self.register_buffer("mean", torch.zeros(n_features))
        self.register_buffer("std", torch.ones(n_features))

    @torch.no_grad()
    def fit(self, frames: torch.Tensor) -> None:
        """``frames``: (N, F), all frames of the training clips."""
        self.mean.copy_(frames.mean(0))
        self.std.copy_(frames.std(0).clamp_min(1e-3))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return (x - self.mean) / self.std


class _WeightScale(nn.Module):
    """Grams <-> standardised weight, buffers fitted on the training targets."""

    def __init__(self) -> None:
        super().__init__()
        self.register_buffer("mean_g", torch.tensor(15.0))
        self.register_buffer("std_g", torch.tensor(13.0))

    @torch.no_grad()
    def fit(self, weights_g: torch.Tensor) -> None:
        w = weights_g[torch.isfinite(weights_g)]
        if len(w):
            self.mean_g.fill_(float(w.mean()))
            self.std_g.fill_(max(float(w.std()) if len(w) > 1 else 1.0, 1e-3))

    def to_grams(self, z: torch.Tensor) -> torch.Tensor:
        return self.mean_g + self.std_g * z

    def to_z(self, grams: torch.Tensor) -> torch.Tensor:
        return (grams - self.mean_g) / self.std_g


def _last_output(rnn_out: torch.Tensor, lengths: torch.Tensor) -> torch.Tensor:
    """Output at each sequence's last valid frame: (B, T, H), (B,) -> (B, H)."""
    idx = (lengths.to(rnn_out.device) - 1).clamp_min(0).view(-1, 1, 1).expand(-1, 1, rnn_out.shape[2])
    return rnn_out.gather(1, idx).squeeze(1)


def _two_layers(cell: str, n_features: int, hidden: tuple[int, int]) -> nn.ModuleList:
    """Two stacked recurrent layers of ``cell``: F -> hidden[0] -> hidden[1]."""
    rnn = CELLS[cell]
    return nn.ModuleList([rnn(n_features, hidden[0], batch_first=True), rnn(hidden[0], hidden[1], batch_first=True)])


def _run_packed(rnns: nn.ModuleList, x: torch.Tensor, lengths: torch.Tensor) -> torch.Tensor:
    """Stacked recurrent layers over padded input: (B, T, F) -> last valid output (B, H)."""
    packed = pack_padded_sequence(x, lengths.cpu(), batch_first=True, enforce_sorted=False)
    for rnn in rnns:
        packed, _ = rnn(packed)
    out, _ = pad_packed_sequence(packed, batch_first=True)
    return _last_output(out, lengths)


class PaperNet(nn.Module):
    """Two recurrent layers -> dense output on the last frame (the paper's shape, any cell).

    Parameters
    ----------
    n_features : int
    hidden : (int, int)
        Units of the two recurrent layers.
    n_out : int
        Logits for material (one per label, at least 2), 1 for weight.
    cell : {"gru", "lstm", "rnn"}
    task : {"material", "weight"}
        Classifier or regressor, said outright (a one-label classifier is an error, not a regressor).
    """

    def __init__(self, n_features: int, hidden: tuple[int, int], n_out: int, cell: str = "gru",
                 task: str = "material") -> None:
        super().__init__()
        if task not in ("material", "weight"):
            raise ValueError(f"PaperNet task must be 'material' or 'weight', got {task!r}")
        if (task == "weight") != (n_out == 1) or n_out < 1:
            raise ValueError(f"a {task} PaperNet needs {'1 output' if task == 'weight' else '2 or more labels'}, "
                             f"got n_out={n_out}")
        self.config = {"n_features": n_features, "hidden": list(hidden), "n_out": n_out, "cell": cell, "task": task}
        self.norm = Standardizer(n_features)
        self.rnns = _two_layers(cell, n_features, hidden)
        self.head = nn.Linear(hidden[1], n_out)
        self.scale = _WeightScale()

    @property
    def is_regressor(self) -> bool:
        return self.config["task"] == "weight"

    def forward(self, x: torch.Tensor, lengths: torch.Tensor) -> torch.Tensor:
        """(B, T, F), (B,) -> logits (B, n_out), or standardised weight (B,) for a regressor."""
        out = self.head(_run_packed(self.rnns, self.norm(x), lengths))
        return out.squeeze(1) if self.is_regressor else out


class PaperMaterialNet(PaperNet):
    """The paper's material network: GRU 491 -> GRU 99 -> dense softmax over 10 (returns logits)."""

    def __init__(self, n_features: int = 21, hidden: tuple[int, int] = (491, 99), n_classes: int = 10,
                 cell: str = "gru") -> None:
        super().__init__(n_features, hidden, n_classes, cell)


class PaperWeightNet(PaperNet):
    """The paper's weight network: LSTM 376 -> LSTM 69 -> dense linear (grams through ``self.scale``)."""

    def __init__(self, n_features: int = 27, hidden: tuple[int, int] = (376, 69), cell: str = "lstm") -> None:
        super().__init__(n_features, hidden, 1, cell, task="weight")


def gaussian_nll(mean_z: torch.Tensor, log_std_z: torch.Tensor, target_z: torch.Tensor) -> torch.Tensor:
    """Elementwise Gaussian negative log-likelihood; NaN targets (unknown weight) give 0."""
    known = torch.isfinite(target_z)
    t = torch.where(known, target_z, mean_z.detach())
    nll = log_std_z + 0.5 * ((t - mean_z) / log_std_z.exp()) ** 2 + 0.5 * math.log(2 * math.pi)
    return torch.where(known, nll, torch.zeros_like(nll))


class _Heads(nn.Module):
    """Material logits and a Gaussian weight head on a hidden vector."""

    def __init__(self, hidden: int, n_classes: int) -> None:
        super().__init__()
        self.material = nn.Linear(hidden, n_classes)
        self.weight = nn.Linear(hidden, 2)

    def forward(self, h: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        """(..., H) -> logits (..., C), weight mean z (...), weight log-std z (...)."""
        w = self.weight(h)
        return self.material(h), w[..., 0], w[..., 1].clamp(*LOG_STD_RANGE)


class SharedTrunkNet(nn.Module):
    """One recurrent trunk (two layers) with a softmax head and a Gaussian weight head (the paper's next step).

    ``forward(x (B, T, F), lengths (B,)) -> (logits (B, C), mean_z (B,), log_std_z (B,))``; grams through
    ``self.scale``.
    """

    def __init__(self, n_features: int, hidden: tuple[int, int] = (256, 96), n_classes: int = 10,
                 cell: str = "gru") -> None:
        super().__init__()
        self.config = {"n_features": n_features, "hidden": list(hidden), "n_classes": n_classes, "cell": cell}
        self.norm = Standardizer(n_features)
        self.rnns = _two_layers(cell, n_features, hidden)
        self.heads = _Heads(hidden[1], n_classes)
        self.scale = _WeightScale()

    def forward(self, x: torch.Tensor, lengths: torch.Tensor):
        return self.heads(_run_packed(self.rnns, self.norm(x), lengths))


class StreamingNet(nn.Module):
    """The env's sensing core: a shake encoder whose output is cached, and an integrator over shakes.

    Encoder: one GRU over the frames of one shake, its last valid output -> Linear + tanh -> embedding (E,).
    Integrator: a GRU cell over the shakes' embeddings (state (H,), zero at the start of an episode); the
    heads read the integrator state after every shake.

    Parameters
    ----------
    n_features : int
    encoder_hidden, embedding, integrator_hidden : int
    n_classes : int
    """

    def __init__(self, n_features: int, encoder_hidden: int = 128, embedding: int = 64,
                 integrator_hidden: int = 96, n_classes: int = 10) -> None:
        super().__init__()
        self.config = {"n_features": n_features, "encoder_hidden": encoder_hidden, "embedding": embedding,
                       "integrator_hidden": integrator_hidden, "n_classes": n_classes}
        self.norm = Standardizer(n_features)
        self.encoder = nn.GRU(n_features, encoder_hidden, batch_first=True)
        self.project = nn.Linear(encoder_hidden, embedding)
        self.integrator = nn.GRUCell(embedding, integrator_hidden)
        self.heads = _Heads(integrator_hidden, n_classes)
        self.scale = _WeightScale()

    def encode(self, x: torch.Tensor, lengths: torch.Tensor | None = None) -> torch.Tensor:
        """Shakes -> embeddings: (N, T, F), (N,) -> (N, E). ``lengths=None`` means all T frames are valid."""
        z = self.norm(x)
        if lengths is None:
            out, _ = self.encoder(z)
            last = out[:, -1]
        else:
            last = _run_packed(nn.ModuleList([self.encoder]), z, lengths)
        return torch.tanh(self.project(last))

    def step(self, embedding: torch.Tensor, state: torch.Tensor | None):
        """One shake: (B, E), state (B, H) or None -> (new state (B, H), logits, mean_z, log_std_z)."""
        state = self.integrator(embedding, state)
        return (state, *self.heads(state))

    def forward(self, x: torch.Tensor, lengths: torch.Tensor, n_shakes: torch.Tensor):
        """Sequences of shakes, heads after every shake.

        Parameters
        ----------
        x : (B, S, T, F) frames; lengths : (B, S) frames per shake; n_shakes : (B,) valid shakes per sequence.

        Returns
        -------
        logits (B, S, C), mean_z (B, S), log_std_z (B, S); entries past ``n_shakes`` are computed from padding
        and must be masked by the caller.
        """
        b, s, t, f = x.shape
        lens = lengths.reshape(-1).clamp_min(1)
        emb = self.encode(x.reshape(b * s, t, f), lens).reshape(b, s, -1)
        state, outs = None, []
        for i in range(s):
            state, *heads = self.step(emb[:, i], state)
            outs.append(heads)
        logits, mean_z, log_std_z = (torch.stack(o, dim=1) for o in zip(*outs, strict=True))
        return logits, mean_z, log_std_z


_KINDS = {"paper": PaperNet, "shared": SharedTrunkNet, "streaming": StreamingNet}


def build_network(kind: str, config: dict) -> nn.Module:
    """Rebuild a network from the ``kind`` and ``config`` a checkpoint stores."""
    if kind not in _KINDS:
        raise ValueError(f"unknown network kind {kind!r}; known: {sorted(_KINDS)}")
    config = dict(config)
    if "hidden" in config:
        config["hidden"] = tuple(config["hidden"])
    return _KINDS[kind](**config)


def with_new_heads(model: nn.Module, n_classes: int) -> nn.Module:
    """A copy of a classifier with its trunk kept (standardiser, recurrent layers, the streaming core's
    projection and integrator) and fresh output heads for ``n_classes`` labels: fine-tuning a net trained on
    the simulator for another label set. The weight head is fresh too (the target may be another)."""
    kind = network_kind(model)
    if kind == "paper" and model.is_regressor:
        raise ValueError("a weight regressor has no material head to replace: start from a material net")
    config = {**model.config, ("n_out" if kind == "paper" else "n_classes"): n_classes}
    new = build_network(kind, config)
    kept = {k: v for k, v in model.state_dict().items() if not k.startswith(("head.", "heads."))}
    new.load_state_dict(kept, strict=False)
    return new


def network_kind(model: nn.Module) -> str:
    for kind, cls in _KINDS.items():
        if isinstance(model, cls):
            return kind
    raise TypeError(f"not a classifiers network: {type(model).__name__}")
