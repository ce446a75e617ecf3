#!/usr/bin/env bash
# Make an ALSA capture device that "hears" a WAV file, for testing the ear microphones without ears.
#
#   scripts/setup_audio_loopback.sh HOME_DIR WAV [DEVICE]
#
# Writes HOME_DIR/.asoundrc defining DEVICE (default nico_ears): an ALSA `file` PCM whose capture side reads
# the WAV's frames (converted to raw S16_LE stereo 48 kHz next to it) and whose slave is ALSA's `null` device,
# wrapped in `plug` so that PortAudio may open it in any format. Run a program with HOME=HOME_DIR and
# PortAudio lists DEVICE; recording from it returns the WAV's samples, in order, as fast as they are read
# (the null slave does not pace them). Needs libasound2 (a dependency of libportaudio2) and, for the
# conversion, the project's venv (soundfile). Prints the device name.
set -euo pipefail
[ $# -ge 2 ] || { echo "usage: $0 HOME_DIR WAV [DEVICE]" >&2; exit 2; }
home=$(mkdir -p "$1" && cd "$1" && pwd)
wav=$2
device=${3:-nico_ears}
repo=$(cd "$(dirname "$0")/.." && pwd)
python=${PYTHON:-$repo/.venv/bin/python}
raw="$home/$device.raw"
"$python" - "$wav" "$raw" <<'PY'
import sys

import numpy as np
import soundfile as sf

audio, sr = sf.read(sys.argv[1], dtype="int16", always_2d=True)
if sr != 48000:
    sys.exit(f"{sys.argv[1]} is at {sr} Hz; the ears record 48000 Hz")
if audio.shape[1] == 1:
    audio = np.repeat(audio, 2, axis=1)
if audio.shape[1] != 2:
    sys.exit(f"{sys.argv[1]} has {audio.shape[1]} channels; need mono or stereo")
np.ascontiguousarray(audio, dtype="<i2").tofile(sys.argv[2])
PY
cat > "$home/.asoundrc" <<CONF
# Written by nico-shake's scripts/setup_audio_loopback.sh: $device hears $wav.
pcm.${device}_raw {
    type file
    slave.pcm "null"
    file "/dev/null"
    infile "$raw"
    format "raw"
}
pcm.$device {
    type plug
    slave { pcm "${device}_raw" format S16_LE rate 48000 channels 2 }
}
CONF
echo "$device"
