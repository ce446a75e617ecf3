"""Modal synthesis of the capsule's contents: impacts -> force pulses -> ringing modes -> sound at the capsule.

Every impact is a force pulse whose area is its impulse and whose width is the Hertz contact time
``t_c = 2.87 (m*^2 / (R* E*^2 v))^(1/5)`` (short, stiff contacts are bright; long, soft ones dull). The pulses
excite the shell's ring modes (wall impacts fully, grain-on-grain impacts through the pile at a lower
gain) and the grains' own modes, each a damped two-pole resonator (van den Doel & Pai's modal model); the
pulse itself also radiates a click. A proxy grain standing for ``k`` real grains renders each of its
impacts as ``k`` impacts of single grains spread over the time the clump takes to arrive.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import signal as sps

from ..capsules import ShellModel
from ..physics.impacts import Impacts
from ..physics.scene import Contents

__all__ = ["GrainVoice", "contact_time", "effective_modulus", "grain_impacts", "render_modes", "resonate", "ring_shell"]

PILE_TRANSFER = 0.3  # share of a grain-on-grain impact that reaches the shell through the pile (tuned)
BOUNCES = 3  # a clump's grains rattle a few times each when it arrives (tuned)
MAX_SUB_IMPACTS = 400  # per proxy impact: above this the rest is left to the granular layer
SPEED_SPREAD = 0.35  # lognormal sigma of single-grain speeds around their clump's speed (tuned)
CLICK_SCALE = 0.25  # click against modal ringing at click_gain 1 (tuned)
PULSE_WIDTHS_S = np.geomspace(20e-6, 640e-6, 6)  # pulse widths are rounded to these to share convolutions


def contact_time(m_eff: np.ndarray, r_eff: float, e_eff: float, speed: np.ndarray) -> np.ndarray:
    """Hertz contact duration (s) of a sphere of effective mass/radius on a surface of modulus ``e_eff``."""
    return 2.87 * (m_eff**2 / (r_eff * e_eff**2 * np.maximum(speed, 1e-3))) ** 0.2


def effective_modulus(e1: float, nu1: float, e2: float, nu2: float) -> float:
    """Hertz's effective modulus (Pa) of two bodies' Young's moduli ``e`` and Poisson ratios ``nu``."""
    return 1.0 / ((1 - nu1**2) / e1 + (1 - nu2**2) / e2)


@dataclass(frozen=True)
class GrainVoice:
    """The modes one capsule's grains ring with: ``freqs`` (families, modes) Hz, ``t60`` and ``gains``."""

    freqs: np.ndarray
    t60: np.ndarray
    gains: np.ndarray

    @classmethod
    def draw(cls, contents: Contents, rng: np.random.Generator, *, families: int = 3) -> GrainVoice:
        """Grains differ: each family of grains gets its own jittered mode frequencies."""
        m = contents.material
        base = np.asarray(m.mode_freqs, dtype=float)
        freqs = base * np.exp(rng.normal(0.0, m.mode_jitter, size=(families, len(base))))
        t60 = np.broadcast_to(np.asarray(m.mode_t60, dtype=float), freqs.shape)
        gains = np.broadcast_to(1.0 / np.arange(1, len(base) + 1), freqs.shape)
        return cls(freqs, t60, gains)


@dataclass(frozen=True)
class SingleImpacts:
    """Impacts of single real grains: time (s), impulse (N s), contact time (s), on the shell, family."""

    time_s: np.ndarray
    impulse: np.ndarray
    width_s: np.ndarray
    on_shell: np.ndarray
    family: np.ndarray


def grain_impacts(
    impacts: Impacts, contents: Contents, shell: ShellModel, rng: np.random.Generator, *, families: int = 3
) -> SingleImpacts:
    """Expand proxy impacts into impacts of the real grains they stand for."""
    m = contents.material
    k = contents.grains_per_proxy
    n_sub = np.full(len(impacts), int(min(round(k * BOUNCES), MAX_SUB_IMPACTS)) if k > 1 else 1)
    idx = np.repeat(np.arange(len(impacts)), n_sub)
    speed = impacts.speed[idx] * (rng.lognormal(0.0, SPEED_SPREAD, size=len(idx)) if k > 1 else 1.0)
    spread = np.clip(2 * contents.proxy_radius / impacts.speed, 0.001, 0.025)[idx]
    time_s = impacts.time_s[idx] + (rng.uniform(0, 1, len(idx)) * spread if k > 1 else 0.0)
    # Of a clump's grains only its front layer (about k^(-1/3) of them) meets the wall; the others hit grains.
    wall_share = min(1.0, k ** (-1 / 3))
    on_shell = impacts.on_shell[idx] & (rng.uniform(0, 1, len(idx)) < wall_share)
    grain_mass = contents.proxy_mass / max(k, 1.0)
    if m.contact_radius is None:
        r_grain = float(np.cbrt(3 * grain_mass / (4 * np.pi * m.density)))
    else:
        r_grain = np.exp(rng.uniform(*np.log(m.contact_radius), size=len(idx)))
    e_wall = effective_modulus(m.youngs_modulus, m.poisson, shell.youngs_modulus, shell.poisson)
    e_grain = effective_modulus(m.youngs_modulus, m.poisson, m.youngs_modulus, m.poisson)
    m_eff = np.where(on_shell, grain_mass, grain_mass / 2)
    width = np.where(
        on_shell,
        contact_time(m_eff, r_grain, e_wall, speed),
        contact_time(m_eff, r_grain / 2, e_grain, speed),
    )
    impulse = (1 + m.restitution) * m_eff * speed
    return SingleImpacts(time_s, impulse, width, on_shell, rng.integers(0, families, size=len(idx)))


def _pulse_train(times: np.ndarray, impulse: np.ndarray, width: np.ndarray, n: int, sr: int) -> np.ndarray:
    """Force (n,): half-sine pulses of area ``impulse`` (N s, scaled to N by the sample rate)."""
    out = np.zeros(n)
    at = np.round(times * sr).astype(np.int64)
    inside = (at >= 0) & (at < n)
    bins = np.abs(np.log(width[:, None] / PULSE_WIDTHS_S[None, :])).argmin(axis=1)
    for b, w in enumerate(PULSE_WIDTHS_S):
        sel = inside & (bins == b)
        if not sel.any():
            continue
        train = np.bincount(at[sel], weights=impulse[sel] * sr, minlength=n)
        taps = max(1, round(w * sr))
        kernel = np.sin(np.pi * (np.arange(taps) + 0.5) / taps)
        # at most 31 taps: direct convolution beats FFT overlap-add (7 ms a call at 48 kHz against under 1 ms)
        out += np.convolve(train, kernel / kernel.sum())[:n]
    return out


def resonate(force: np.ndarray, freqs: np.ndarray, t60: np.ndarray, gains: np.ndarray, sr: int) -> np.ndarray:
    """Sum of damped two-pole resonators driven by ``force`` (n,); each rings with unit peak per unit input."""
    out = np.zeros_like(force)
    for f, t, g in zip(np.ravel(freqs), np.ravel(t60), np.ravel(gains), strict=True):
        if f >= 0.48 * sr:
            continue
        radius = np.exp(-6.91 / (t * sr))
        theta = 2 * np.pi * f / sr
        out += sps.lfilter([g * np.sin(theta)], [1.0, -2 * radius * np.cos(theta), radius**2], force)
    return out


def ring_shell(force: np.ndarray, shell: ShellModel, t60_scale: float, sr: int) -> np.ndarray:
    """The capsule shell's ring modes driven by ``force`` (n,); ``t60_scale`` is the grip's damping."""
    return resonate(force, np.asarray(shell.mode_freqs), np.asarray(shell.mode_t60) * t60_scale,
                    np.asarray(shell.mode_gains), sr)


def render_modes(
    single: SingleImpacts,
    voice: GrainVoice,
    shell: ShellModel,
    *,
    shell_t60_scale: float,
    n_samples: int,
    sample_rate: int,
    click_gain: float,
    wall_force: np.ndarray | None = None,
) -> np.ndarray:
    """Sound (n_samples,) at the capsule, in newtons of modal force (the caller scales it to pressure);
    ``wall_force`` (n_samples,) is a further force on the shell (grains scraping it) that rings it as impacts do."""
    sr = sample_rate
    shell_force = _pulse_train(
        single.time_s, single.impulse * np.where(single.on_shell, 1.0, PILE_TRANSFER), single.width_s,
        n_samples, sr,
    )
    if wall_force is not None:
        shell_force += wall_force
    out = ring_shell(shell_force, shell, shell_t60_scale, sr)
    grain_force = np.zeros(n_samples)
    for fam in range(len(voice.freqs)):
        sel = single.family == fam
        if sel.any():
            force = _pulse_train(single.time_s[sel], single.impulse[sel], single.width_s[sel], n_samples, sr)
            grain_force += force
            out += resonate(force, voice.freqs[fam], voice.t60[fam], voice.gains[fam], sr)
    # The grain's own acceleration during contact radiates the pulse's derivative: a click.
    return out + click_gain * CLICK_SCALE * np.diff(grain_force, prepend=0.0)
