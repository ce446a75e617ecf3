"""The demo: shake all 30 capsules in the simulator, write their audio and a grid of spectrograms.

    python -m nico_shake_env.demo [--out out/demo] [--seed 0] [--angle 0] [--frequency 1.0] [--count 2]

Writes ``<out>/<capsule>.flac`` (48 kHz stereo) and ``<out>/spectrograms.png`` (materials as rows,
fill samples 1-3 as columns, left ear).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import soundfile as sf
from tqdm import tqdm

from .backends import SimBackend
from .capsules import CAPSULES, MATERIALS
from .cli import ArgumentParser, refuses_bad_input
from .commands import ShakeCommand


def spectrogram_grid(clips: dict[str, np.ndarray], sample_rate: int, path: Path) -> None:
    """Save a 10 x 3 grid of log spectrograms (left ear) of ``clips`` keyed by capsule id."""
    import librosa
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(len(MATERIALS), 3, figsize=(9, 16), sharex=True, sharey=True)
    for row, material in enumerate(MATERIALS):
        for col in range(3):
            capsule_id = f"{material}-{col + 1}"
            audio = clips[capsule_id][:, 0]
            spec = librosa.amplitude_to_db(np.abs(librosa.stft(audio, n_fft=1024, hop_length=256)), ref=1.0)
            ax = axes[row, col]
            ax.imshow(spec, origin="lower", aspect="auto", vmin=-100, vmax=0, cmap="magma",
                      extent=(0, len(audio) / sample_rate, 0, sample_rate / 2000))
            weight = next(c.weight_g for c in CAPSULES if c.id == capsule_id)
            ax.set_title(f"{capsule_id} ({weight} g)", fontsize=8)
            if col == 0:
                ax.set_ylabel("kHz", fontsize=7)
    for ax in axes[-1]:
        ax.set_xlabel("s", fontsize=7)
    fig.suptitle("Simulated NICO shakes, left ear (dB re full scale)")
    fig.tight_layout()
    fig.savefig(path, dpi=80)
    plt.close(fig)


@refuses_bad_input
def main(argv: list[str] | None = None) -> Path:
    parser = ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("out/demo"))
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--angle", type=float, default=0.0)
    parser.add_argument("--frequency", type=float, default=1.0)
    parser.add_argument("--count", type=int, default=2)
    parser.add_argument("--capsules", default=None, help="comma-separated ids (default: all 30)")
    args = parser.parse_args(argv)
    command = ShakeCommand(args.angle, args.frequency, args.count)
    ids = args.capsules.split(",") if args.capsules else [c.id for c in CAPSULES]
    args.out.mkdir(parents=True, exist_ok=True)
    backend = SimBackend(seed=args.seed)
    clips = {}
    try:
        for capsule_id in tqdm(ids, desc="shaking", unit="capsule"):
            backend.load(capsule_id)
            rec = backend.shake(command)
            sf.write(args.out / f"{capsule_id}.flac", rec.audio, rec.sample_rate, subtype="PCM_24")
            clips[capsule_id] = rec.audio
    finally:
        backend.close()
    if len(clips) == len(CAPSULES):
        spectrogram_grid(clips, backend.sample_rate, args.out / "spectrograms.png")
    print(f"wrote {len(clips)} clips to {args.out}")
    return args.out


if __name__ == "__main__":
    main()
