"""The simulated NICO: physical sense checks, determinism, containment and bad input.

Each check is a measurement on the simulator's output, averaged over a few hand-overs where one shake is
noisy by design. Noise sources are switched off where they would mask what is measured.
"""

import numpy as np
import pytest

from nico_shake_env import ShakeCommand, get_capsule
from nico_shake_env.audio.friction import SCRAPE_GAIN, scrape_force
from nico_shake_env.audio.modal import (
    GrainVoice,
    contact_time,
    effective_modulus,
    grain_impacts,
    render_modes,
    ring_shell,
)
from nico_shake_env.backends import SimBackend
from nico_shake_env.capsules import CAPSULE_SHELL, MATERIAL_MODELS
from nico_shake_env.physics.impacts import Impacts, extract_impacts
from nico_shake_env.physics.scene import build_scene, plan_contents
from nico_shake_env.physics.shaker import PhysicsLog, Shaker, interior_distance
from nico_shake_env.physics.trajectory import ServoPlan, plan_shakes


def _rms_db(audio: np.ndarray) -> float:
    return float(10 * np.log10(np.mean(audio.astype(np.float64) ** 2) + 1e-30))


@pytest.fixture(scope="module")
def quiet():
    backend = SimBackend(seed=3, ego_noise=False, background=False)
    yield backend
    backend.close()


def _mean_over_handovers(backend, capsule_id, command, stat, n=3):
    values = []
    for _ in range(n):
        backend.load(capsule_id)
        values.append(stat(backend.shake(command).audio))
    return float(np.mean(values))


def test_recording_contract():
    backend = SimBackend(seed=0)
    backend.load("rice-2")
    rec = backend.shake(ShakeCommand(90, 1.5, 3))
    assert rec.audio.dtype == np.float32 and rec.audio.shape[1] == 2 and rec.sample_rate == 48000
    assert len(rec.segments) == 3 and rec.segments[0][0] == 0 and rec.segments[-1][1] == len(rec.audio)
    assert len(rec.audio) == pytest.approx(2.0 * 48000, rel=0.01)  # strokes last whole physics steps
    elbow = rec.joints["l_elbow_y"]
    assert elbow.min() < 92 and elbow.max() > 112  # NICO's demo stroke, 89 -> 116 degrees
    assert np.allclose(rec.joints["l_wrist_z"][-10:], 90, atol=3)
    assert np.isfinite(rec.audio).all() and np.abs(rec.audio).max() < 1.0
    assert rec.capsule_id == "rice-2"


def _pooled(capsule_id, command, stat, seeds=(3, 7, 11), n=6):
    """``stat`` of one shake, averaged over ``n`` hand-overs on each of ``seeds``' quiet simulators: one grasp's
    draw of the contents moves a recording's loudness by about 2 dB and its ring by a factor of 3, and MuJoCo's
    contacts are chaotic, so a few hand-overs give another answer on another machine."""
    values = []
    for seed in seeds:
        backend = SimBackend(seed=seed, ego_noise=False, background=False)
        values.append(_mean_over_handovers(backend, capsule_id, command, stat, n=n))
        backend.close()
    return float(np.mean(values))


# Simulator 4's fill damps the shell (test_a_heavier_fill_damps_the_shells_ring), which takes about 1.4 dB of the
# heavy fill's loudness: over 6 hand-overs on each seed heavy coins are 4.2-5.7 dB louder than light ones, sand
# 2.5-5.2 dB, and gravel only 0.8-1.4 dB (2.3-4.5 on simulator 3, measured last stop).
@pytest.mark.parametrize(("material", "margin_db"), [("coins", 1.5), ("gravel", 0.0), ("sand", 1.5)])
def test_heavier_fills_are_louder(material, margin_db):
    command = ShakeCommand(0, 1.5, 2)
    light = _pooled(f"{material}-1", command, _rms_db)
    heavy = _pooled(f"{material}-3", command, _rms_db)
    assert heavy > light + margin_db


def test_still_arm_makes_no_impacts():
    scene = build_scene(get_capsule("coins-3"))
    shaker = Shaker(scene)
    shaker.handover(np.random.default_rng(0))
    hold = np.full(500, shaker.data.qpos[scene.elbow_qpos])
    log = shaker.run(ServoPlan(hold, np.zeros(500), 0, np.array([0, 500])))
    impacts = extract_impacts(log, scene.contents.proxy_mass)
    assert len(impacts) == 0
    rng = np.random.default_rng(0)
    single = grain_impacts(impacts, scene.contents, scene.shell, rng)
    audio = render_modes(single, GrainVoice.draw(scene.contents, rng), scene.shell, shell_t60_scale=1.0,
                         n_samples=48000, sample_rate=48000, click_gain=1.0)
    assert not audio.any()  # what is left in a recording of a still arm is the background alone


def _sliding_log(speed: float, force: float, steps: int = 1000, dt: float = 0.003) -> PhysicsLog:
    """One proxy resting on the wall with normal ``force`` (N) for ``steps`` steps, moving at ``speed`` along it."""
    z = np.zeros(steps)
    every = np.arange(steps)
    return PhysicsLog(dt, z, z, z, np.zeros((steps, 3)), np.full((steps, 1), speed), every, np.zeros(steps, int),
                      np.full(steps, -1), np.full(steps, force))


def test_a_grain_that_cannot_roll_scrapes_as_loud_as_its_friction_power():
    """Shards, coins and nuts slide on the wall and scrape; round grains roll and granular fills hiss instead. The
    scrape's rms is ``SCRAPE_GAIN sqrt(mu N v)``: twice the speed or the load is 3 dB louder, a still grain silent."""
    assert {m for m, model in MATERIAL_MODELS.items() if model.slides} == {"coins", "glass", "nuts"}
    contents = plan_contents(get_capsule("glass-2"))

    def rms(speed, force):
        out = scrape_force(_sliding_log(speed, force), contents, np.random.default_rng(0), start_step=0,
                           n_samples=96000, sample_rate=48000)
        return float(np.sqrt(np.mean(out**2)))

    mu = MATERIAL_MODELS["glass"].friction
    assert rms(0.2, 0.01) == pytest.approx(SCRAPE_GAIN * np.sqrt(mu * 0.01 * 0.2), rel=0.02)
    assert rms(0.4, 0.01) == pytest.approx(np.sqrt(2) * rms(0.2, 0.01), rel=0.02)
    assert rms(0.2, 0.02) == pytest.approx(np.sqrt(2) * rms(0.2, 0.01), rel=0.02)
    assert rms(0.0, 0.01) == 0.0


def test_a_shard_meets_the_wall_with_a_corner_or_an_edge():
    """A shard's contact radius is drawn per impact between its bounds, so its clicks last from an edge's to a
    corner's (1.32x longer): every width lies between the two Hertz times, and both ends occur."""
    contents = plan_contents(get_capsule("glass-2"))
    n = 400
    impacts = Impacts(np.linspace(0, 0.9, n), np.zeros(n, int), np.full(n, -1), np.full(n, 0.3))
    single = grain_impacts(impacts, contents, CAPSULE_SHELL, np.random.default_rng(0))
    m = MATERIAL_MODELS["glass"]
    e_wall = effective_modulus(m.youngs_modulus, m.poisson, CAPSULE_SHELL.youngs_modulus, CAPSULE_SHELL.poisson)
    grain_mass = contents.proxy_mass / contents.grains_per_proxy
    wall = single.on_shell
    speed = single.impulse[wall] / ((1 + m.restitution) * grain_mass)
    corner, edge = (contact_time(grain_mass, radius, e_wall, speed) for radius in m.contact_radius)
    longer = single.width_s[wall] / edge
    assert np.all(longer >= 1 - 1e-9) and np.all(single.width_s[wall] <= corner * (1 + 1e-9))
    assert longer.min() < 1.05 and longer.max() > 0.95 * (m.contact_radius[1] / m.contact_radius[0]) ** 0.2


def _ring_ms(audio: np.ndarray) -> float:
    """Time (ms) for the smoothed energy to fall 30 dB after its peak."""
    env = np.convolve(audio[:, 0].astype(np.float64) ** 2, np.ones(48) / 48, "same")
    k = int(env.argmax())
    below = np.flatnonzero(env[k:] < env[k] * 1e-3)
    return (below[0] if len(below) else len(env) - k) / 48.0


def test_coins_ring_longer_than_sand():
    """Coins ring with their own modes, sand grains have none: 1.4-2.0 times longer over 6 hand-overs a seed."""
    command = ShakeCommand(0, 1.0, 1)
    assert _pooled("coins-2", command, _ring_ms) > 1.3 * _pooled("sand-2", command, _ring_ms)


def test_a_heavier_fill_damps_the_shells_ring():
    """The fill resting on the wall damps its ring (particle damping): a cue to the weight, whatever the material."""
    knock = np.zeros(48000)
    knock[0] = 1.0

    def ring(capsule_id):
        damping = CAPSULE_SHELL.fill_damping(get_capsule(capsule_id).weight_g * 1e-3)
        return _ring_ms(ring_shell(knock, CAPSULE_SHELL, damping, 48000)[:, None])

    assert CAPSULE_SHELL.fill_damping(0.0) == 1.0
    herbs, sand_1, sand_3, coins_3 = (ring(c) for c in ("herbs-1", "sand-1", "sand-3", "coins-3"))
    assert herbs > sand_1 > sand_3 > coins_3
    assert coins_3 < 0.5 * herbs  # 61.8 g of coins on a 4 g shell more than halve its ring


def test_wrist_angle_changes_the_sound(quiet):
    """Gravel travels the capsule's length as one slug at 0 degrees and strikes its side wall across the axis at 90
    (benchmarks/movement_physics.py): their spectral centroids differ by 6 spreads of one shake's on simulator 5.
    Coins, this test's capsule until simulator 4, scrape at both angles since and differ by one spread."""
    import librosa

    def centroid(audio):
        return float(librosa.feature.spectral_centroid(y=audio[:, 0], sr=48000).mean())

    at0 = [_mean_over_handovers(quiet, "gravel-2", ShakeCommand(0, 1.0, 1), centroid, n=1) for _ in range(5)]
    at90 = [_mean_over_handovers(quiet, "gravel-2", ShakeCommand(90, 1.0, 1), centroid, n=1) for _ in range(5)]
    spread = max(np.std(at0), np.std(at90))
    assert abs(np.mean(at0) - np.mean(at90)) > spread


def test_same_seed_same_audio_bit_for_bit():
    def record(seed):
        backend = SimBackend(seed=seed, noise_gain=0.1)
        backend.load("glass-2")
        return backend.shake(ShakeCommand(45, 1.0, 2)).audio

    a, b, c = record(7), record(7), record(8)
    assert np.array_equal(a, b)
    assert not np.array_equal(a, c)


def test_load_uses_the_given_generator():
    backend = SimBackend(seed=0)
    backend.load("nuts-1", rng=np.random.default_rng(5))
    a = backend.shake(ShakeCommand(0, 1.0, 1)).audio
    backend.load("nuts-1", rng=np.random.default_rng(5))
    assert np.array_equal(a, backend.shake(ShakeCommand(0, 1.0, 1)).audio)


@pytest.mark.parametrize("capsule_id", ["coins-1", "rice-3", "sand-3", "stone-3", "plastic-3"])
def test_contents_never_leave_the_capsule(capsule_id):
    scene = build_scene(get_capsule(capsule_id))
    shaker = Shaker(scene)
    rng = np.random.default_rng(11)
    shaker.handover(rng)
    for angle, frequency in ((0, 2.0), (90, 2.0), (45, 0.5)):
        plan = plan_shakes(ShakeCommand(angle, frequency, 2), wrist_now_rad=shaker.wrist_rad,
                           dt=scene.model.opt.timestep, rng=rng)
        shaker.run(plan)
        inside = interior_distance(shaker.grain_positions(), scene.shell.inner_radius, scene.shell.inner_half_length)
        assert (inside <= 0).all()
    assert all(w.number == 0 for w in shaker.data.warning)


def test_bad_input():
    backend = SimBackend(seed=0)
    with pytest.raises(RuntimeError, match="before load"):
        backend.shake(ShakeCommand())
    with pytest.raises(ValueError, match="valid ids"):
        backend.load("coins-4")
    with pytest.raises(ValueError, match="noise_gain"):
        SimBackend(noise_gain=1.5)


def test_empty_noise_folder_is_named(tmp_path):
    with pytest.raises((ValueError, FileNotFoundError), match=str(tmp_path)):
        SimBackend(noise_gain=0.1, noise_dir=tmp_path)
