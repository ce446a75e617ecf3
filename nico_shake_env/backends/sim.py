"""The simulated NICO: MuJoCo shakes the capsule, the contacts of its contents make the sound.

Per shake: servo references -> MuJoCo (arm + shell + proxy grains) -> impacts -> modal and granular
synthesis at the capsule -> the two ears (KEMAR HRIRs, near-field level and delay) -> office reverb ->
servo ego noise, office background and, at ``noise_gain`` g, external noise mixed in as the paper did.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..audio.ambient import ego_noise, office_background
from ..audio.binaural import spatialize
from ..audio.friction import scrape_force
from ..audio.granular import render_granular
from ..audio.mixing import ExternalNoise
from ..audio.modal import GrainVoice, grain_impacts, render_modes
from ..audio.room import RoomBank, add_room
from ..capsules import CAPSULES, Capsule, get_capsule
from ..commands import ShakeCommand
from ..physics.impacts import extract_impacts
from ..physics.scene import Scene, build_scene
from ..physics.shaker import Shaker
from ..physics.trajectory import plan_shakes
from ..recording import SAMPLE_RATE, Recording, segments
from ..version import SIM_VERSION

__all__ = ["SimBackend"]

# The microphones' gain: everything the ears hear is scaled by it alike (signal, ego noise, office), so the
# signal-to-noise ratios stay as tuned against the real NICO clip. At the first tuning (gain 1) the hardest coin
# and stone shakes reached full scale; MIC_GAIN leaves headroom so that at most 1 % of shakes over every capsule
# at every movement of the env's grid clip (benchmarks/sim_speed.py --headroom), as a recordist sets the preamp.
MIC_GAIN = 0.5
PASCAL_PER_NEWTON = 0.0012 * MIC_GAIN  # modal force at the capsule -> signal units (tuned by ear against the NICO clip)
EGO_LEVEL = 0.0015 * MIC_GAIN  # servo ego noise, signal RMS at full no-load speed (tuned to the real NICO clip)
BACKGROUND_LEVEL = 0.0004 * MIC_GAIN  # office background RMS, about -68 dBFS at gain 1


@dataclass
class _Handover:
    """What stays fixed while the capsule is in the hand."""

    capsule: Capsule
    shaker: Shaker
    voice: GrainVoice
    shell_t60_scale: float
    room: int


class SimBackend:
    """The embedded default backend.

    Parameters
    ----------
    seed : int, optional
        Seeds the Generator used when ``load`` is given none.
    noise_gain : float
        External noise mixing gain g in [0, 1] (the paper's gain factor); 0 mixes in nothing.
    noise_dir : path, optional
        Folder of noise clips for ``noise_gain`` (default: the shipped ``assets/noise``).
    ego_noise, background : bool
        Servo and office noise on or off.
    """

    name = "sim"
    sample_rate = SAMPLE_RATE

    def __init__(
        self,
        seed: int | None = None,
        *,
        noise_gain: float = 0.0,
        noise_dir: str | Path | None = None,
        ego_noise: bool = True,
        background: bool = True,
    ) -> None:
        self._rng = np.random.default_rng(seed)
        self.noise = ExternalNoise(noise_gain, noise_dir)
        self._ego = ego_noise
        self._background = background
        self._scenes: dict[str, Scene] = {}
        self._state: _Handover | None = None
        self._renderer = None  # ((model, size), mujoco.Renderer), made on the first render
        self.timings: dict[str, float] = {}  # wall seconds per stage of the last shake (for benchmarks)
        self.cpu_timings: dict[str, float] = {}  # CPU seconds (this process) per stage of the last shake
        self.load_timings: dict[str, float] = {}  # "wall", "cpu" seconds of the last hand-over (scene build excluded)

    sim_version = SIM_VERSION
    handover = None  # every load is a new hand-over
    capsule_ids = tuple(c.id for c in CAPSULES)

    @property
    def settings(self) -> dict:
        """What a dataset recorded from this backend must say about it."""
        return {"noise_gain": self.noise.gain, "ego_noise": self._ego, "background": self._background,
                "sim_version": SIM_VERSION}

    def check_commands(self, commands: Sequence[ShakeCommand], capsule_ids: Sequence[str] | None = None) -> None:
        """The simulator plays every command in :class:`ShakeCommand`'s ranges: nothing to refuse."""

    @property
    def capsule(self) -> Capsule | None:
        return self._state.capsule if self._state else None

    def load(self, capsule_or_id: Capsule | str, rng: np.random.Generator | None = None, *,
             noise_gain: float | None = None, handover: int | None = None) -> None:
        """Hand ``capsule`` to the robot: a new hand-over, new grain arrangement and new draws from ``rng``."""
        capsule = get_capsule(capsule_or_id)
        if rng is not None:
            self._rng = rng
        if noise_gain is not None:
            self.noise.gain = noise_gain
        rng = self._rng
        if capsule.id not in self._scenes:
            self._scenes[capsule.id] = build_scene(capsule)
        wall, cpu = time.perf_counter(), time.process_time()
        shaker = Shaker(self._scenes[capsule.id])
        shaker.handover(rng)
        self.load_timings = {"wall": time.perf_counter() - wall, "cpu": time.process_time() - cpu}
        self._state = _Handover(
            capsule=capsule,
            shaker=shaker,
            voice=GrainVoice.draw(shaker.scene.contents, rng),
            # how firmly the fingers damp the shell, times how much the fill does
            shell_t60_scale=float(rng.uniform(0.7, 1.3)) * shaker.scene.shell.fill_damping(capsule.weight_g * 1e-3),
            room=int(rng.integers(len(RoomBank.load_default().rir))),
        )

    def shake(self, command: ShakeCommand) -> Recording:
        """Shake the loaded capsule as ``command`` says; the contents keep their state between calls."""
        if self._state is None:
            raise RuntimeError("SimBackend.shake called before load(capsule)")
        st, rng, sr = self._state, self._rng, self.sample_rate
        shaker = st.shaker
        dt = shaker.scene.model.opt.timestep
        clock = (time.perf_counter(), time.process_time())
        plan = plan_shakes(command, wrist_now_rad=shaker.wrist_rad, dt=dt, rng=rng)
        log = shaker.run(plan)
        clock = self._lap("physics", clock)
        start = plan.preroll
        n = int(round((log.steps - start) * dt * sr))
        contents = shaker.scene.contents
        impacts = extract_impacts(log, contents.proxy_mass, start_step=start)
        if contents.material.granular:
            source = render_granular(
                impacts, contents, log.grain_speed[start:].mean(axis=1), dt, shaker.scene.shell, rng,
                shell_t60_scale=st.shell_t60_scale, n_samples=n, sample_rate=sr,
            )
        else:
            single = grain_impacts(impacts, contents, shaker.scene.shell, rng)
            scrape = (scrape_force(log, contents, rng, start_step=start, n_samples=n, sample_rate=sr)
                      if contents.material.slides else None)
            source = render_modes(
                single, st.voice, shaker.scene.shell, shell_t60_scale=st.shell_t60_scale, n_samples=n,
                sample_rate=sr, click_gain=contents.material.click_gain, wall_force=scrape,
            )
        clock = self._lap("synthesis", clock)
        audio = spatialize(source * PASCAL_PER_NEWTON, log.capsule_pos[start:], sr)
        audio = add_room(audio, st.room)
        clock = self._lap("ears_and_room", clock)
        if self._ego:
            audio += EGO_LEVEL * ego_noise(np.abs(log.elbow_speed[start:]), n, sr, rng)
        if self._background:
            audio += office_background(n, sr, rng, level=BACKGROUND_LEVEL)
        audio = np.clip(self.noise.mix(audio, rng, sr), -1.0, 1.0)  # the ADC's full scale, as datasets store it
        self._lap("noise", clock)
        steps = plan.shake_starts - start
        bounds = np.minimum(np.round(steps * dt * sr).astype(int), n)
        times = np.arange(log.steps - start) * dt
        return Recording(
            audio=np.ascontiguousarray(audio, dtype=np.float32),
            sample_rate=sr,
            segments=segments(bounds),
            command=command,
            joints={"l_elbow_y": np.degrees(log.elbow[start:]), "l_wrist_z": np.degrees(log.wrist[start:])},
            joint_times_s=times,
            capsule_id=st.capsule.id,
        )

    def render(self, size: int = 480) -> np.ndarray | None:
        """The arm and capsule as they are now: uint8 (size, size, 3), or None before ``load``."""
        if self._state is None:
            return None
        import mujoco

        scene = self._state.shaker.scene
        if self._renderer is None or self._renderer[0] != (scene.model, size):
            self._close_renderer()
            self._renderer = ((scene.model, size), mujoco.Renderer(scene.model, size, size))
        renderer = self._renderer[1]
        camera = mujoco.MjvCamera()
        camera.lookat[:] = (0.03, 0.12, 0.0)
        camera.distance, camera.azimuth, camera.elevation = 0.45, 150.0, -15.0
        renderer.update_scene(self._state.shaker.data, camera)
        return renderer.render()

    def _close_renderer(self) -> None:
        if self._renderer is not None:
            self._renderer[1].close()
            self._renderer = None

    def _lap(self, stage: str, since: tuple[float, float]) -> tuple[float, float]:
        now = (time.perf_counter(), time.process_time())
        self.timings[stage] = now[0] - since[0]
        self.cpu_timings[stage] = now[1] - since[1]
        return now

    def close(self) -> None:
        self._close_renderer()
        self._state = None
        self._scenes.clear()
