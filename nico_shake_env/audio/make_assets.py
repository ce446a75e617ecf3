"""Regenerate the shipped audio assets: ``python -m nico_shake_env.audio.make_assets``.

Writes, deterministically (fixed seed):

* ``nico_shake_env/assets/audio/hrir_kemar.npz``: MIT KEMAR HRIRs for the left hemisphere.
* ``nico_shake_env/assets/audio/office_rirs.npz``: reflections-only two-ear RIRs of four small offices.
* ``nico_shake_env/assets/noise/*.flac``: six synthetic external-noise clips.

This is the only module that needs the ``[assets]`` extra (slab, pyroomacoustics); the runtime reads
the written files with numpy / soundfile only.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import soundfile as sf
from scipy.signal import resample_poly

from nico_shake_env.audio.noise_clips import NOISE_CLIPS
from nico_shake_env.package_data import asset_path
from nico_shake_env.recording import SAMPLE_RATE

SEED = 20180901
ASSETS = asset_path("audio")  # run from a checkout (an editable install): it writes the package's source files
NOISE_DIR = asset_path("noise")

HRIR_TAPS = 256
HRIR_PRE_ONSET = 8  # samples kept before the earliest onset in the bank
HRIR_AZIMUTHS = np.arange(0, 181, 10)  # front (0) over the left side (90) to the back (180)
HRIR_ELEVATIONS = np.arange(-30, 41, 10)
HRIR_SOURCE = ("MIT KEMAR HRTF measurements, Gardner & Martin (1994), 'HRTF Measurements of a KEMAR "
               "Dummy-Head Microphone', MIT Media Lab Tech. Rep. 280 (full set, 1.4 m); loaded with "
               "slab.HRTF.kemar() (slab >= 1.8), resampled 44.1 -> 48 kHz, truncated to 256 taps")

# (length, width, height) m, RT60 s: small offices.
ROOMS = (((4.0, 5.0, 2.8), 0.3), ((4.5, 5.5, 2.8), 0.4), ((5.0, 6.0, 3.0), 0.5), ((6.0, 7.0, 3.0), 0.6))
RIR_SECONDS = 0.4
EAR_OFFSET_M = 0.075
SOURCE_DISTANCE_M = 0.10  # capsule to the left microphone

NOISE_SECONDS = 3.0
NOISE_PEAK_DBFS = -3.0


def make_hrir_bank(path: Path) -> dict:
    """Select, resample and truncate the KEMAR HRIRs; save to ``path``; return the arrays."""
    import slab

    hrtf = slab.HRTF.kemar()
    polar = hrtf.sources.vertical_polar.astype(float)
    # slab convention check: at azimuth 90 the channel 0 (left) energy must dominate -> azimuth counts
    # counter-clockwise from the front, 90 = left, like the head frame (x forward, y left).
    side = np.flatnonzero((np.abs(polar[:, 0] - 90) < 0.01) & (np.abs(polar[:, 1]) < 0.01))[0]
    energy = np.sum(np.asarray(hrtf.data[side].data) ** 2, axis=0)
    if not energy[0] > 4 * energy[1]:
        raise RuntimeError(f"unexpected slab azimuth convention: ear energies at azimuth 90 are {energy}")

    chosen = []
    for el in HRIR_ELEVATIONS:
        ring = np.flatnonzero(np.abs(polar[:, 1] - el) < 0.01)
        for az in HRIR_AZIMUTHS:
            gap = np.abs((polar[ring, 0] - az + 180) % 360 - 180)
            if gap.min() <= 5 and ring[gap.argmin()] not in chosen:
                chosen.append(ring[gap.argmin()])
    raw = np.stack([np.asarray(hrtf.data[i].data, dtype=float) for i in chosen])  # (K, 512, 2) at 44.1 kHz
    hrir = resample_poly(raw, 160, 147, axis=1)
    onsets = np.argmax(np.abs(hrir) > 0.1 * np.abs(hrir).max(axis=(1, 2), keepdims=True), axis=1).min()
    start = max(int(onsets) - HRIR_PRE_ONSET, 0)
    kept = hrir[:, start : start + HRIR_TAPS]
    kept[:, -32:] *= np.hanning(64)[32:, None]
    bank = {
        "azimuth_deg": np.round(polar[chosen, 0], 2).astype(np.float32),
        "elevation_deg": np.round(polar[chosen, 1], 2).astype(np.float32),
        "hrir": kept.astype(np.float32),
        "sample_rate": np.int64(SAMPLE_RATE),
        "source": np.str_(HRIR_SOURCE),
    }
    np.savez_compressed(path, **bank)
    retained = np.sum(kept**2) / np.sum(hrir**2)
    print(f"{path}: {len(chosen)} directions, {HRIR_TAPS} taps, {retained:.4f} of the energy kept")
    return bank


def make_office_rirs(path: Path, rng: np.random.Generator) -> dict:
    """Simulate the offices (image sources), remove the direct path, save to ``path``."""
    import pyroomacoustics as pra

    taps = int(RIR_SECONDS * SAMPLE_RATE)
    fade = np.hanning(2 * int(0.02 * SAMPLE_RATE))[-int(0.02 * SAMPLE_RATE) :]
    rirs, drr = [], []
    for dims, rt60 in ROOMS:
        dims = np.array(dims)
        centre = np.r_[rng.uniform(1.0, dims[:2] - 1.0), rng.uniform(1.1, 1.4)]  # robot head on a table
        yaw = rng.uniform(0, 2 * np.pi)
        left_axis = np.array([-np.sin(yaw), np.cos(yaw), 0.0])
        mics = np.stack([centre + EAR_OFFSET_M * left_axis, centre - EAR_OFFSET_M * left_axis], axis=1)
        capsule = mics[:, 0] + SOURCE_DISTANCE_M * left_axis
        absorption, max_order = pra.inverse_sabine(rt60, dims)

        def simulate(order: int, dims=dims, absorption=absorption, mics=mics, capsule=capsule) -> list:
            room = pra.ShoeBox(dims, fs=SAMPLE_RATE, materials=pra.Material(absorption), max_order=order)
            room.add_source(capsule)
            room.add_microphone_array(mics)
            room.compute_rir()
            return [np.asarray(room.rir[m][0], dtype=float) for m in range(2)]

        full, direct = simulate(max_order), simulate(0)
        left_direct = direct[0]
        t0 = int(np.argmax(np.abs(left_direct)))  # direct arrival at the near (left) microphone
        scale = 1.0 / np.sum(left_direct)  # direct path at the near mic -> unit amplitude
        tail = np.zeros((taps, 2))
        for m in range(2):
            refl = full[m].copy()
            refl[: len(direct[m])] -= direct[m]
            seg = refl[t0 : t0 + taps] * scale
            tail[: len(seg), m] = seg
        tail[-len(fade) :] *= fade[:, None]
        rirs.append(tail)
        drr.append(10 * np.log10(1.0 / np.sum(tail[:, 0] ** 2)))
        print(f"room {dims} RT60 {rt60} s: max_order {max_order}, DRR at the near ear {drr[-1]:.1f} dB")
    bank = {
        "rir": np.stack(rirs).astype(np.float32),
        "rt60_s": np.array([rt for _, rt in ROOMS], dtype=np.float32),
        "room_dims": np.array([d for d, _ in ROOMS], dtype=np.float32),
        "drr_db": np.array(drr, dtype=np.float32),
        "sample_rate": np.int64(SAMPLE_RATE),
    }
    np.savez_compressed(path, **bank)
    return bank


def make_noise_clips(folder: Path, seed: int) -> None:
    """Synthesise the external-noise clips and write them as 16-bit FLAC, peak -3 dBFS."""
    n = int(NOISE_SECONDS * SAMPLE_RATE)
    peak = 10 ** (NOISE_PEAK_DBFS / 20)
    for i, (name, synth) in enumerate(NOISE_CLIPS.items()):
        clip = synth(n, SAMPLE_RATE, np.random.default_rng([seed, i]))
        clip = clip * (peak / np.max(np.abs(clip)))
        sf.write(folder / f"{name}.flac", clip, SAMPLE_RATE, subtype="PCM_16", format="FLAC")
        print(f"{folder / name}.flac")


def main() -> None:
    ASSETS.mkdir(parents=True, exist_ok=True)
    NOISE_DIR.mkdir(parents=True, exist_ok=True)
    make_hrir_bank(ASSETS / "hrir_kemar.npz")
    make_office_rirs(ASSETS / "office_rirs.npz", np.random.default_rng(SEED))
    make_noise_clips(NOISE_DIR, SEED)


if __name__ == "__main__":
    main()
