"""Compare simulated shakes with the one public real recording of NICO shaking a capsule.

Both are taken as the real clip is: 16 kHz mono, the first 625 ms. Prints each material's energy share per
band (dB, STFT 480 / hop 240 as in ``recordings/nico-online-sample/README.md``), its largest deviation
from the real clip over the bands from 1 to 8 kHz, and its crest factor (peak / RMS).

    python benchmarks/fidelity_report.py [--real PATH] [--seed 0]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import librosa
import numpy as np
import soundfile as sf

from nico_shake_env import CAPSULES, MATERIALS, ShakeCommand
from nico_shake_env.backends import SimBackend

BANDS_HZ = ((0, 250), (250, 1000), (1000, 2000), (2000, 4000), (4000, 8000))
COMPARED = slice(2, 5)  # the bands from 1 to 8 kHz
DEFAULT_REAL = Path(__file__).resolve().parents[1] / "recordings" / "nico-online-sample" / "online_pred_sample.wav"


def band_shares_db(mono16k: np.ndarray) -> np.ndarray:
    """Energy share (dB) of each band in ``BANDS_HZ`` of a 16 kHz mono clip: shape (5,)."""
    power = np.abs(librosa.stft(mono16k.astype(np.float32), n_fft=480, hop_length=240)) ** 2
    freqs = librosa.fft_frequencies(sr=16000, n_fft=480)
    energy = np.array([power[(freqs >= lo) & (freqs < hi)].sum() for lo, hi in BANDS_HZ])
    return 10 * np.log10(energy / energy.sum() + 1e-20)


def crest_factor(x: np.ndarray) -> float:
    return float(np.abs(x).max() / np.sqrt(np.mean(x**2)))


def as_real_clip(audio: np.ndarray, sample_rate: int) -> np.ndarray:
    """Stereo audio -> 16 kHz mono, first 625 ms."""
    mono = librosa.resample(audio.mean(axis=1), orig_sr=sample_rate, target_sr=16000)
    return mono[:10_000]


def _row(name: str, bands: np.ndarray, deviation: str, crest: float) -> str:
    return f"{name:10s} " + " ".join(f"{v:10.1f}" for v in bands) + f"  {deviation:>11s} {crest:6.1f}"


def main(argv: list[str] | None = None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--real", type=Path, default=DEFAULT_REAL)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)
    real, sr = sf.read(args.real, dtype="float32")
    real_bands = band_shares_db(real if real.ndim == 1 else real.mean(axis=1))
    print(f"{'clip':10s} " + " ".join(f"{lo}-{hi}".rjust(10) for lo, hi in BANDS_HZ) + "  max|d| 1-8k  crest")
    print(_row("real", real_bands, "", crest_factor(real)))
    backend = SimBackend(seed=args.seed)
    rows = {}
    for material in MATERIALS:
        capsule = next(c for c in CAPSULES if c.material == material and c.id.endswith("-2"))
        backend.load(capsule)
        clip = as_real_clip(backend.shake(ShakeCommand(0.0, 1.0, 1)).audio, backend.sample_rate)
        bands = band_shares_db(clip)
        dev = float(np.abs(bands - real_bands)[COMPARED].max())
        rows[material] = {"bands_db": bands.tolist(), "max_dev_db": dev, "crest": crest_factor(clip)}
        print(_row(material, bands, f"{dev:.1f}", rows[material]["crest"]))
    backend.close()
    median = sorted(rows, key=lambda m: rows[m]["max_dev_db"])[len(rows) // 2]
    print(f"median material by deviation: {median}: max band deviation {rows[median]['max_dev_db']:.1f} dB "
          f"(goal <= 4), crest {rows[median]['crest']:.1f} (goal >= 8)")
    return rows


if __name__ == "__main__":
    main()
