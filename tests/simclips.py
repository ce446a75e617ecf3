"""Clips straight from the simulator, for tests without a dataset folder: ``from simclips import make_sim_clips``."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from classifiers.clips import Clip
from nico_shake_env.backends.sim import SimBackend
from nico_shake_env.capsules import MATERIALS, get_capsule
from nico_shake_env.commands import ShakeCommand
from nico_shake_env.recording import loudest_window

__all__ = ["make_sim_clips"]


def make_sim_clips(capsule_ids: Sequence[str], *, handovers: int = 2, shakes: int = 6, seed: int = 0,
                   angles_deg: Sequence[float] = (0.0, 90.0), frequency_hz: float = 1.0,
                   clip_s: float | None = 0.625, ego_noise: bool = True, background: bool = True) -> list[Clip]:
    """Simulate ``shakes`` shakes per hand-over of each capsule, alternating the wrist angles.

    Returns
    -------
    list of :class:`Clip` with ``group = "<capsule>/h<handover>"``; audio float32 (n, 2) at 48 kHz, trimmed
    to its loudest ``clip_s`` seconds as the recorder trims (None: the whole shake).
    """
    backend = SimBackend(seed, ego_noise=ego_noise, background=background)
    out = []
    for cid in capsule_ids:
        capsule = get_capsule(cid)
        for h in range(handovers):
            backend.load(capsule)
            for i in range(shakes):
                rec = backend.shake(ShakeCommand(angles_deg[i % len(angles_deg)], frequency_hz, 1))
                audio = rec.audio
                if clip_s is not None:
                    audio = loudest_window(audio, int(round(clip_s * rec.sample_rate)))
                out.append(Clip(np.ascontiguousarray(audio), MATERIALS.index(capsule.material), capsule.weight_g,
                                f"{capsule.id}/h{h}"))
    backend.close()
    return out
