"""The real NICO's parts: configuration, the arm behind a safety layer (pypot), the ear microphones (PortAudio).

Nothing here imports pypot or sounddevice at import time; they are imported when a robot or a stream is opened.
"""

from .config import DEFAULT_CONFIG, RobotConfig

__all__ = ["DEFAULT_CONFIG", "RobotConfig"]
