"""NICO's ear microphones through PortAudio (sounddevice), and a file that PortAudio hears as ears.

:class:`Ears` opens a stereo 48 kHz input stream on the first input device whose name contains a substring
(``"pulse"`` by default, as NICO's own recorder does) and reads 16-bit samples: an overflow (samples lost
because nobody read them in time) is an error, not a glitch in a dataset.

:func:`file_device` is the dry run's microphone: it writes an ALSA configuration that defines a capture
device of type ``file`` (reading raw 16-bit frames from a file; its slave is ALSA's ``null`` device, so it is
not paced in real time) and makes ALSA load it, then PortAudio is re-initialised so the device appears: the
samples reach numpy through the same PortAudio, ALSA and sounddevice code as the ears do.
"""

from __future__ import annotations

import os
import tempfile
import threading
from pathlib import Path

import numpy as np

from ..recording import SAMPLE_RATE

__all__ = ["AudioOverflowError", "Ears", "FileDevice", "file_device", "import_sounddevice"]

SD_HINT = ("the ear microphones need sounddevice and PortAudio: pip install 'nico-shake[robot]' and "
           "apt-get install libportaudio2")
ALSA_DEFAULT_CONF = "/usr/share/alsa/alsa.conf"
BLOCK = 1024  # frames per read


class AudioOverflowError(RuntimeError):
    """The input stream lost samples: the recording has a gap."""


def import_sounddevice():
    try:
        import sounddevice
    except (ImportError, OSError) as e:  # OSError: the module is there but libportaudio is not
        raise ImportError(f"{SD_HINT}; importing sounddevice failed: {e}") from e
    return sounddevice


def find_input_device(sd, name: str, channels: int = 2) -> int:
    """Index of the first input device whose name contains ``name`` (case-insensitive) with ``channels``."""
    devices = sd.query_devices()
    fits = [i for i, d in enumerate(devices) if d["max_input_channels"] >= channels]
    for i in fits:  # an exact name first (ALSA lists "x_raw" next to "x"), then the first that contains it
        if devices[i]["name"].split(",")[0].lower() == name.lower():
            return i
    for i in fits:
        if name.lower() in devices[i]["name"].lower():
            return i
    have = [f"{d['name']!r} ({d['max_input_channels']} in)" for d in devices if d["max_input_channels"] > 0]
    raise ValueError(f"no input device with {channels} channels has {name!r} in its name; input devices: "
                     f"{', '.join(have) or 'none'}")


class Ears:
    """Stereo capture from one PortAudio device, one stream per recording."""

    def __init__(self, device: str = "pulse", sample_rate: int = SAMPLE_RATE) -> None:
        self.sd = import_sounddevice()
        self.device_name = device
        self.sample_rate = int(sample_rate)
        find_input_device(self.sd, device)  # fail now, not at the first shake

    def record(self, frames: int) -> Recorder:
        """A started recording of ``frames`` samples (read on a thread); ``.result()`` waits for it."""
        return Recorder(self, frames)

    def close(self) -> None:
        pass


class Recorder:
    """Reads a fixed number of frames from a fresh input stream on a background thread."""

    def __init__(self, ears: Ears, frames: int) -> None:
        self.frames = int(frames)
        self.error: BaseException | None = None
        self._buf = np.zeros((self.frames, 2), dtype=np.int16)
        self._got = 0
        self._stop = threading.Event()
        device = find_input_device(ears.sd, ears.device_name)  # indices change when PortAudio re-initialises
        self.stream = ears.sd.InputStream(samplerate=ears.sample_rate, channels=2, dtype="int16",
                                          device=device, blocksize=BLOCK)
        self.stream.start()
        self._thread = threading.Thread(target=self._run, name="nico-ears", daemon=True)
        self._thread.start()

    def _run(self) -> None:
        try:
            while self._got < self.frames and not self._stop.is_set():
                n = min(BLOCK, self.frames - self._got)
                data, overflowed = self.stream.read(n)
                if overflowed:
                    raise AudioOverflowError(f"the input stream overflowed after {self._got} of {self.frames} "
                                             "samples: samples were lost")
                self._buf[self._got:self._got + len(data)] = data
                self._got += len(data)
        except BaseException as e:  # noqa: BLE001  (handed to the thread that moves the arm)
            self.error = e

    def check(self) -> None:
        """Raise the reader's error, if it had one (called while the arm moves)."""
        if self.error is not None:
            raise self.error

    def result(self, timeout_s: float) -> np.ndarray:
        """float32 (frames, 2) in [-1, 1) once all frames are read."""
        self._thread.join(timeout_s)
        if self._thread.is_alive():
            self.close()
            raise AudioOverflowError(f"the ears delivered {self._got} of {self.frames} samples in time")
        self.check()
        self.close()
        return self._buf.astype(np.float32) / 32768.0

    def close(self) -> None:
        self._stop.set()
        try:
            self.stream.abort()
            self.stream.close()
        except Exception:  # noqa: BLE001  (closing must not hide the error being raised)
            pass
        self._thread.join(1.0)


class FileDevice:
    """An ALSA capture device ``name`` that plays ``infile`` (raw S16_LE stereo) to whoever records it."""

    def __init__(self, name: str, folder: Path, conf: Path, infile: Path) -> None:
        self.name, self.folder, self.conf, self.infile = name, folder, conf, infile

    def feed(self, audio: np.ndarray) -> None:
        """What the next stream opened on the device will read: float (n, 2) in [-1, 1] or int16."""
        audio = np.asarray(audio)
        if audio.dtype != np.int16:
            audio = np.clip(np.round(audio * 32768.0), -32768, 32767).astype(np.int16)
        np.ascontiguousarray(audio.reshape(-1, 2), dtype="<i2").tofile(self.infile)

    def close(self) -> None:
        _remove_conf(self.conf)
        for p in (self.conf, self.infile):
            p.unlink(missing_ok=True)
        try:
            self.folder.rmdir()
        except OSError:
            pass


def alsa_file_conf(name: str, infile: str | Path, sample_rate: int = SAMPLE_RATE) -> str:
    """ALSA config text defining capture device ``name`` that reads raw S16_LE stereo frames from ``infile``."""
    return (f'pcm.{name}_raw {{\n    type file\n    slave.pcm "null"\n    file "/dev/null"\n'
            f'    infile "{infile}"\n    format "raw"\n}}\n'
            f'pcm.{name} {{\n    type plug\n'
            f'    slave {{ pcm "{name}_raw" format S16_LE rate {sample_rate} channels 2 }}\n}}\n')


def file_device(sample_rate: int = SAMPLE_RATE) -> FileDevice:
    """Define a fresh ALSA file device in this process and re-initialise PortAudio so it is listed."""
    sd = import_sounddevice()
    folder = Path(tempfile.mkdtemp(prefix="nico_ears_"))
    name = f"nico_dry_ears_{os.getpid()}_{folder.name.rsplit('_', 1)[-1]}"
    infile, conf = folder / "ears.raw", folder / "asound.conf"
    infile.write_bytes(b"")
    conf.write_text(alsa_file_conf(name, infile, sample_rate))
    if not Path(ALSA_DEFAULT_CONF).exists() and not os.environ.get("ALSA_CONFIG_PATH"):
        raise OSError(f"ALSA's {ALSA_DEFAULT_CONF} is missing: is libasound2 installed?")
    with _LOCK:
        paths = _config_paths()
        os.environ["ALSA_CONFIG_PATH"] = ":".join(paths + [str(conf)])
        _reinit(sd)
    return FileDevice(name, folder, conf, infile)


_LOCK = threading.Lock()


def _config_paths() -> list[str]:
    current = os.environ.get("ALSA_CONFIG_PATH", "")
    return [p for p in current.split(":") if p] or [ALSA_DEFAULT_CONF]


def _remove_conf(conf: Path) -> None:
    with _LOCK:
        paths = [p for p in _config_paths() if p != str(conf)]
        if paths == [ALSA_DEFAULT_CONF]:
            os.environ.pop("ALSA_CONFIG_PATH", None)
        else:
            os.environ["ALSA_CONFIG_PATH"] = ":".join(paths)


def _reinit(sd) -> None:
    """Re-read the device list: ALSA reloads its configuration when ALSA_CONFIG_PATH names other files,
    and PortAudio enumerates devices only when it initialises (sounddevice's documented way to refresh)."""
    sd._terminate()
    sd._initialize()
