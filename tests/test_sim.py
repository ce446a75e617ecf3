"""The simulated NICO: physical sense checks, determinism, containment and bad input.

The physical checks (marked ``physics``) assert a bound the physics justifies. Where MuJoCo's chaotic contacts make
one shake noisy, the effect is pooled over enough hand-overs to clear its bound by 3 standard errors on the machine
it was sized on (``physics_stats``); noise sources are switched off where they would mask what is measured.
"""

import mujoco
import numpy as np
import pytest
from physics_stats import assert_exceeds, paired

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
from nico_shake_env.physics.impacts import WINDOW_S, Impacts, extract_impacts
from nico_shake_env.physics.scene import build_scene, plan_contents
from nico_shake_env.physics.shaker import PhysicsLog, Shaker, interior_distance
from nico_shake_env.physics.trajectory import ServoPlan, plan_shakes


def _rms_db(audio: np.ndarray) -> float:
    return float(10 * np.log10(np.mean(audio.astype(np.float64) ** 2) + 1e-30))


@pytest.fixture(scope="module")
def quiet():
    backend = SimBackend(ego_noise=False, background=False)
    yield backend
    backend.close()


def _handovers(backend, capsule_id, command, stat, seeds) -> np.ndarray:
    """``stat`` of one shake after each hand-over, the hand-over's and the shake's draws from ``default_rng(seed)``."""
    values = []
    for seed in seeds:
        backend.load(capsule_id, rng=np.random.default_rng(seed))
        values.append(stat(backend.shake(command).audio))
    return np.array(values)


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


@pytest.mark.physics
@pytest.mark.parametrize(("material", "handovers"),
                         [("coins", 6), ("sand", 10), pytest.param("gravel", 120, marks=pytest.mark.slow)])
def test_heavier_fills_are_louder(quiet, material, handovers):
    """Three times the fill puts three times the momentum into the wall at each turn of the stroke, more than its
    damping of the shell takes back: the heavy capsule is louder than the light one (bound 0 dB), over hand-overs
    paired by seed. Heavy gravel is only about 0.6 dB louder, under one hand-over's spread: its case pools 120
    hand-overs and runs with ``-m slow``."""
    command = ShakeCommand(0, 1.5, 4)
    light, heavy = (_handovers(quiet, f"{material}-{k}", command, _rms_db, range(handovers)) for k in (1, 3))
    assert_exceeds(paired(heavy, light), f"{material}: heavy - light, dB")


@pytest.mark.physics
def test_still_arm_makes_no_impacts():
    """Settled contents in a still arm do not move: no impact, no sound (a property the physics fixes)."""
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


@pytest.mark.physics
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


@pytest.mark.physics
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


@pytest.mark.physics
def test_coins_ring_longer_than_sand(quiet):
    """Coins ring with their own modes, sand grains have none, so a coin shake's sound takes longer to fall 30 dB
    (bound: log ratio 0), over 10 hand-overs of each capsule paired by seed with the sand capsule of its number."""
    command = ShakeCommand(0, 1.0, 1)

    def log_ring(material):
        return np.concatenate([np.log(_handovers(quiet, f"{material}-{k}", command, _ring_ms, range(10)))
                               for k in (1, 2, 3)])

    assert_exceeds(paired(log_ring("coins"), log_ring("sand")), "log(coins' ring / sand's)")


@pytest.mark.physics
def test_a_heavier_fill_damps_the_shells_ring():
    """The fill resting on the wall damps its ring (particle damping): a cue to the weight, whatever the material.
    No MuJoCo, no draw: the shell model fixes it, so it needs no pooling."""
    knock = np.zeros(48000)
    knock[0] = 1.0

    def ring(capsule_id):
        damping = CAPSULE_SHELL.fill_damping(get_capsule(capsule_id).weight_g * 1e-3)
        return _ring_ms(ring_shell(knock, CAPSULE_SHELL, damping, 48000)[:, None])

    assert CAPSULE_SHELL.fill_damping(0.0) == 1.0
    herbs, sand_1, sand_3, coins_3 = (ring(c) for c in ("herbs-1", "sand-1", "sand-3", "coins-3"))
    assert herbs > sand_1 > sand_3 > coins_3
    assert coins_3 < 0.5 * herbs  # 61.8 g of coins on a 4 g shell more than halve its ring


def _shell_forces(shaker: Shaker, plan: ServoPlan) -> tuple[np.ndarray, np.ndarray]:
    """Step ``plan``; per step and grain the number of its contacts with the shell (steps, n) and their net force
    on it in the capsule frame (steps, n, 3), read off the scene's contact sensors."""
    s, m, d = shaker.scene, shaker.scene.model, shaker.data
    n = s.contents.n_proxies
    found, force = np.empty((len(plan.elbow), n)), np.empty((len(plan.elbow), n, 3))
    for k, ctrl in enumerate(zip(plan.elbow, plan.wrist, strict=True)):
        d.ctrl[:] = ctrl
        mujoco.mj_step(m, d)  # leaves the sensors and the capsule's frame at the step's start, both alike
        shell = d.sensordata[: 4 * n].reshape(n, 4)
        found[k], force[k] = shell[:, 0], shell[:, 1:] @ d.xmat[s.capsule_body].reshape(3, 3)
    return found, force


def _shell_impulses(scene, angle_deg: float, seed: int) -> np.ndarray:
    """Impulse vectors (capsule frame, N s) of the shell impacts in one 1 Hz shake at ``angle_deg`` after a hand-over
    drawn from ``default_rng(seed)``: each impact's force summed over the window ``extract_impacts`` sums."""
    shaker = Shaker(scene)
    rng = np.random.default_rng(seed)
    shaker.handover(rng)
    dt = scene.model.opt.timestep
    plan = plan_shakes(ShakeCommand(angle_deg, 1.0, 1), wrist_now_rad=shaker.wrist_rad, dt=dt, rng=rng)
    found, force = _shell_forces(shaker, plan)
    steps, n = found.shape
    k, a = np.nonzero(found > 0)
    none = np.zeros(steps)
    log = PhysicsLog(dt, none, none, none, np.zeros((steps, 3)), np.zeros((steps, n)), k, a, np.full(len(k), -1),
                     np.linalg.norm(force[k, a], axis=1))
    hits = extract_impacts(log, scene.contents.proxy_mass, start_step=plan.preroll)
    onset = plan.preroll + np.round(hits.time_s / dt).astype(int)
    window = max(1, round(WINDOW_S / dt))
    return np.array([force[i : i + window, g].sum(axis=0) for i, g in zip(onset, hits.a, strict=True)]).reshape(-1, 3)


def _axial_share(impulses: np.ndarray) -> float:
    """The share of the impulses' summed size that lies along the capsule's axis (z); 0.5 for random directions."""
    return float(np.abs(impulses[:, 2]).sum() / np.linalg.norm(impulses, axis=1).sum())


@pytest.mark.physics
def test_wrist_angle_turns_the_impacts_from_the_ends_to_the_side():
    """At 0 degrees the stroke runs along the capsule's axis and gravel travels its length as one slug onto an end
    cap: its impacts on the shell push along the axis. At 90 degrees the stroke runs across the axis and the grains
    strike the side wall. Bound: the axial share of the impulse is larger at 0 than at 90 degrees (0 for the
    difference), over 2 hand-overs of each capsule, each drawn again from its seed for the other angle."""
    shares = {0: [], 90: []}
    for capsule_id in ("gravel-1", "gravel-2", "gravel-3"):
        scene = build_scene(get_capsule(capsule_id))
        for seed in range(2):
            for angle, values in shares.items():
                values.append(_axial_share(_shell_impulses(scene, angle, seed)))
    print(f"axial share of the impulse: {np.mean(shares[0]):.2f} at 0 degrees, {np.mean(shares[90]):.2f} at 90")
    assert_exceeds(paired(shares[0], shares[90]), "axial share, 0 - 90 degrees")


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


@pytest.mark.physics
@pytest.mark.parametrize("capsule_id", ["coins-1", "rice-3", "sand-3", "stone-3", "plastic-3"])
def test_contents_never_leave_the_capsule(capsule_id):
    """The walls hold whatever the shake: every grain ends inside and MuJoCo warns of nothing (no pooling: a bound
    every trajectory must keep)."""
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
