"""Compare simulated shakes with the one public real recording of NICO shaking a capsule.

Both are taken as the real clip is: 16 kHz mono, the first 625 ms, STFT 480 / hop 240 (as in
``recordings/nico-online-sample/README.md``). For each material, one 0-degree 1 Hz shake of each of its three
capsules (a hand-over each): the energy share (dB) of the bands 1-2, 2-4 and 4-8 kHz, the absolute deviation
from the real clip's per band averaged over the three capsules, its largest band, and the crest factor
(peak / RMS, mean and least of the three). Goals: every material's largest band within 6 dB, the median of
the ten within 3 dB, crest factor at least 8 for every material.

    python benchmarks/fidelity_report.py [--real PATH] [--seed 0]
"""

from __future__ import annotations

from pathlib import Path

import librosa
import numpy as np
import soundfile as sf

from nico_shake_env import CAPSULES, MATERIALS, ShakeCommand
from nico_shake_env.backends import SimBackend
from nico_shake_env.cli import ArgumentParser, add_json_option, write_json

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


def main(argv: list[str] | None = None) -> dict:
    parser = ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--real", type=Path, default=DEFAULT_REAL)
    parser.add_argument("--seed", type=int, default=0)
    add_json_option(parser)
    args = parser.parse_args(argv)
    real, _ = sf.read(args.real, dtype="float32")
    real_bands = band_shares_db(real if real.ndim == 1 else real.mean(axis=1))[COMPARED]
    names = [f"{lo // 1000}-{hi // 1000} kHz" for lo, hi in BANDS_HZ[COMPARED]]
    print(f"{'material':10s} " + " ".join(f"{n:>9s}" for n in names) + "   " +
          " ".join(f"{'|d| ' + n:>13s}" for n in names) + f" {'max |d|':>8s} {'crest':>6s} {'min':>5s}")
    print(f"{'real':10s} " + " ".join(f"{v:9.1f}" for v in real_bands) + " " * (3 + 14 * len(names)) +
          f"{'':8s} {crest_factor(real):6.1f}")
    backend = SimBackend(seed=args.seed)
    rows = {}
    for material in MATERIALS:
        bands, crests = [], []
        for capsule in (c for c in CAPSULES if c.material == material):
            backend.load(capsule)
            clip = as_real_clip(backend.shake(ShakeCommand(0.0, 1.0, 1)).audio, backend.sample_rate)
            bands.append(band_shares_db(clip)[COMPARED])
            crests.append(crest_factor(clip))
        bands = np.array(bands)
        dev = np.abs(bands - real_bands).mean(axis=0)  # per band, averaged over the three capsules
        rows[material] = {"bands_db": bands.mean(axis=0).tolist(), "deviation_db": dev.tolist(),
                          "max_dev_db": float(dev.max()), "crest": float(np.mean(crests)),
                          "crest_min": float(np.min(crests))}
        r = rows[material]
        print(f"{material:10s} " + " ".join(f"{v:9.1f}" for v in r["bands_db"]) + "   " +
              " ".join(f"{v:13.1f}" for v in dev) + f" {r['max_dev_db']:8.1f} {r['crest']:6.1f} {r['crest_min']:5.1f}")
    backend.close()
    worst = np.array([r["max_dev_db"] for r in rows.values()])
    crest = np.array([r["crest"] for r in rows.values()])
    median = float(np.median(worst))
    print(f"largest band deviation: {worst.max():.1f} dB ({MATERIALS[int(worst.argmax())]}; goal <= 6 for every "
          f"material, {int((worst <= 6).sum())} of 10 meet it); median of the ten {median:.1f} dB (goal <= 3); "
          f"crest factor least {crest.min():.1f} ({MATERIALS[int(crest.argmin())]}; goal >= 8)")
    result = {"materials": rows, "median_max_dev_db": median, "max_dev_db": float(worst.max()),
              "min_crest": float(crest.min())}
    write_json(result, args.json)
    return result


if __name__ == "__main__":
    main()
