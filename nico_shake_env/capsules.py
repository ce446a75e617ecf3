"""The 30 capsules of the paper and the physical model of each fill material.

Fill weights are Table II of Eppe et al. (IROS 2018). The paper names the materials but not their grains;
the grain models below are chosen from everyday facts, with the source of each number in a comment.
Numbers marked "tuned" are set so that the synthesis sounds plausible and are not measurements.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

__all__ = [
    "CAPSULES",
    "CAPSULE_SHELL",
    "MATERIALS",
    "MATERIAL_MODELS",
    "Capsule",
    "MaterialModel",
    "ShellModel",
    "get_capsule",
]

MATERIALS: tuple[str, ...] = (
    "coins", "glass", "gravel", "herbs", "nuts", "plastic", "rice", "sand", "stone", "sugar",
)

# Paper, Table II: fill weight in grams of samples 1, 2, 3.
_FILL_WEIGHTS_G: dict[str, tuple[float, float, float]] = {
    "coins": (20.7, 39.1, 61.8),
    "glass": (6.3, 12.6, 18.9),
    "gravel": (10.4, 20.4, 29.9),
    "herbs": (1.0, 2.0, 3.0),
    "nuts": (9.9, 20.1, 30.1),
    "plastic": (1.7, 3.4, 5.2),
    "rice": (4.5, 9.0, 13.5),
    "sand": (8.0, 16.0, 24.1),
    "stone": (4.5, 7.3, 10.8),
    "sugar": (4.0, 8.0, 12.0),
}


@dataclass(frozen=True)
class MaterialModel:
    """What the simulator needs to know about one fill material.

    Sizes are in metres, masses in kilograms, frequencies in Hz, decay times (T60) in seconds.
    ``shape`` is the MuJoCo geom of a simulated grain: ``"sphere"``, ``"cylinder"`` (a disc or hex nut, size
    = radius, half-height) or ``"box"`` (a shard, half-sizes).
    """

    name: str
    shape: str
    grain_size: tuple[float, ...]
    grain_mass: float
    density: float  # of the solid, kg/m^3
    youngs_modulus: float  # Pa
    poisson: float
    restitution: float  # against the capsule's polypropylene wall
    friction: float
    mode_freqs: tuple[float, ...]  # the grain's own ringing modes
    mode_t60: tuple[float, ...]
    mode_jitter: float  # relative spread of mode frequencies from grain to grain
    click_gain: float  # rigid-body radiation of the grain during contact, relative to the modes (tuned)
    granular: bool = False  # too many grains to simulate: a stochastic layer renders them
    grain_band: tuple[float, float] = (0.0, 0.0)  # granular layer: centre frequency (Hz) and Q
    # Radius of curvature (m) where a grain touches, which sets its Hertz contact time: (smallest, largest), drawn
    # log-uniformly per impact (a tumbling shard meets the wall with whichever corner or edge comes first); None: the
    # sphere of its mass
    contact_radius: tuple[float, float] | None = None

    @property
    def slides(self) -> bool:
        """A grain that is not round (a shard, a disc, a nut) cannot roll: it slides along the wall and scrapes."""
        return self.shape != "sphere" and not self.granular

    def grain_count(self, weight_g: float) -> int:
        """Number of real grains in a fill of ``weight_g`` grams (at least 1)."""
        return max(1, round(weight_g * 1e-3 / self.grain_mass))


@dataclass(frozen=True)
class ShellModel:
    """The capsule: a hollow polypropylene cylinder with hemispherical ends."""

    outer_diameter: float = 0.030  # paper: 3 cm
    length: float = 0.050  # paper: 5 cm
    wall: float = 0.001  # 1 mm, typical of thin-walled PP toy capsules
    youngs_modulus: float = 1.5e9  # polypropylene, 1.3-1.8 GPa (MatWeb)
    poisson: float = 0.42
    density: float = 900.0  # polypropylene, 0.90 g/cm^3
    # Ring (n = 2..6) bending modes of a thin cylinder, f_n = c h n(n^2-1) / (2 pi sqrt(12) R^2 sqrt(n^2+1))
    # with c = sqrt(E / rho (1 - nu^2)) = 1.4 km/s, h = 1 mm, R = 14.5 mm: 0.75, 2.1, 4.1, 6.6, 9.7 kHz.
    # The hemispherical end caps add a mode between n = 2 and n = 3, near 1.45 kHz (tuned).
    mode_freqs: tuple[float, ...] = (750.0, 1450.0, 2100.0, 4100.0, 6600.0, 9700.0)
    # PP loss factor eta ~ 0.05-0.1 (Ashby), T60 = 2.2 / (eta f); the fingers holding it add damping (tuned).
    mode_t60: tuple[float, ...] = (0.035, 0.025, 0.02, 0.012, 0.008, 0.006)
    mode_gains: tuple[float, ...] = (0.3, 0.9, 1.0, 1.4, 1.4, 0.6)  # tuned to the real NICO clip's spectrum

    @property
    def inner_radius(self) -> float:
        return self.outer_diameter / 2 - self.wall

    @property
    def inner_half_length(self) -> float:
        """Half-length of the straight part of the interior (the ends are hemispheres)."""
        return self.length / 2 - self.outer_diameter / 2

    @property
    def inner_volume(self) -> float:
        r, h = self.inner_radius, self.inner_half_length
        return math.pi * r * r * 2 * h + 4 / 3 * math.pi * r**3

    @property
    def mass(self) -> float:
        """kg: the wall, a cylinder and two hemispherical caps of thickness ``wall`` (4.0 g)."""
        r = self.outer_diameter / 2 - self.wall / 2
        return self.density * self.wall * (2 * math.pi * r * 2 * self.inner_half_length + 4 * math.pi * r * r)

    def fill_damping(self, fill_kg: float) -> float:
        """The factor on the ring modes' T60 from the fill resting on the wall (particle damping): the fill adds a
        loss factor ``FILL_LOSS`` x fill mass / shell mass to the wall's own, ``PP_LOSS``."""
        return PP_LOSS / (PP_LOSS + FILL_LOSS * fill_kg / self.mass)


# Polypropylene's loss factor, the one the shell's T60s imply (T60 = 2.2 / (eta f)).
PP_LOSS = 0.05
# Particle damping: the loss factor a fill as heavy as the shell adds to its ring, tuned by linear probes
# (benchmarks/paper_probes.py), screened on seed 0 and chosen on a paper-protocol recording at seed 7, which no figure
# is reported on: ridge regression of the weight on MFCC-27 statistics errs 0.37x as much as guessing the mean at
# 0.01 (0.39x at 0.0075, 0.42x at 0.005), and a discriminant tells glass from gravel at 0.99 at 0.005 and 0.01 alike.
FILL_LOSS = 0.01
CAPSULE_SHELL = ShellModel()


def _sphere_mass(diameter: float, density: float) -> float:
    return density * math.pi * diameter**3 / 6


# Leissa, Vibration of Plates (NASA SP-160, 1969), the completely free square plate at nu = 0.3: its eight lowest
# modes as omega a^2 sqrt(rho h / D), with a the side and D = E h^3 / 12 (1 - nu^2) the bending stiffness.
FREE_PLATE_MODES = (13.47, 19.60, 24.27, 34.80, 34.80, 61.09, 61.09, 63.69)


def _flakes(sides: tuple[float, float], thickness: float, density: float, youngs_modulus: float, poisson: float,
            *, top_hz: float) -> tuple[float, tuple[float, float]]:
    """Square flakes whose side is log-uniform in ``sides`` (m): their mean mass (kg) and the grain band (centre
    Hz, Q) of their free-plate modes below ``top_hz``, centred on the geometric mean of the modes' frequencies and
    as wide as their spread (one standard deviation of log frequency either side)."""
    lo, hi = sides
    grid = [lo * (hi / lo) ** (i / 64) for i in range(65)]
    wave = thickness * math.sqrt(youngs_modulus / (12 * density * (1 - poisson**2)))  # sqrt(D / rho h), m^2/s
    freqs = [mode * wave / (2 * math.pi * a * a) for a in grid for mode in FREE_PLATE_MODES]
    logs = [math.log(f) for f in freqs if f < top_hz]
    mean = sum(logs) / len(logs)
    sd = math.sqrt(sum((x - mean) ** 2 for x in logs) / len(logs))
    mass = density * thickness * sum(a * a for a in grid) / len(grid)
    return mass, (round(math.exp(mean), -1), round(1 / (math.exp(sd) - math.exp(-sd)), 2))


def _of_flakes(model: MaterialModel, sides: tuple[float, float], thickness: float, *, top_hz: float) -> MaterialModel:
    """``model`` with the grain mass and grain band of flakes of its material (:func:`_flakes`)."""
    mass, band = _flakes(sides, thickness, model.density, model.youngs_modulus, model.poisson, top_hz=top_hz)
    return replace(model, grain_mass=mass, grain_band=band)


MATERIAL_MODELS: dict[str, MaterialModel] = {
    # 1-cent euro coins: 2.30 g, 16.25 mm, 1.67 mm thick, copper-plated steel (European Central Bank).
    # Kirchhoff plate theory puts the (2,0) mode of such a disc near 32 kHz, out of hearing; the audible ring
    # of a small-coin clink is carried by three high modes with long decay (tuned). Below 8 kHz a coin is heard
    # by its rigid-body radiation during the steel-on-steel contact (a few tens of microseconds: a flat click
    # spectrum to 10 kHz), so the click is as strong as the ring (click_gain 1.0, tuned on the real clip's 4-8 kHz
    # share).
    "coins": MaterialModel(
        "coins", "cylinder", (0.008125, 0.000835), 2.30e-3, 6650.0, 200e9, 0.29, 0.55, 0.3,
        mode_freqs=(9600.0, 13800.0, 18900.0), mode_t60=(0.25, 0.18, 0.12), mode_jitter=0.01, click_gain=1.0,
    ),
    # Broken bottle glass, shards ~6 x 5 x 1.5 mm, soda-lime glass 2.5 g/cm^3, E = 70 GPa (MatWeb). A shard's
    # lowest bending mode, 0.16 h / L^2 sqrt(E / rho (1 - nu^2)) with h = 1.5 mm, L = 6 mm, is near 36 kHz: it does
    # not ring audibly, so it has no modes and is heard by the brief contact click of a hard few-millimetre fragment
    # and the shell it rings (a Hertz contact of 0.1 g on polypropylene lasts about 80 us: a click flat to about
    # 10 kHz). A tumbling shard meets the wall with an edge or a corner, never a face: its faces keep the bottle's
    # curvature (radius ~35 mm), flatter than the capsule's concave wall (14.5 mm), so a face laid on the wall touches
    # it along its rim; and glass is far harder than polypropylene, so shaking does not wear its edges round. The
    # contact radius is drawn per impact from 0.05 to 0.2 mm (a corner is sharper than an edge; chosen by the probes
    # that chose FILL_LOSS), which makes a shard's clicks 1.6-2.1x longer (t_c ~ R^-1/5), so duller, than a pebble's
    # of its mass (radius 2.2 mm). A shard cannot roll: where it slides along the wall, its edge scrapes
    # (``audio.friction``).
    "glass": MaterialModel(
        "glass", "box", (0.003, 0.0025, 0.00075), 2500.0 * 0.006 * 0.005 * 0.0015, 2500.0, 70e9, 0.22,
        0.45, 0.4, mode_freqs=(), mode_t60=(), mode_jitter=0.0, click_gain=1.0, contact_radius=(0.00005, 0.0002),
    ),
    # Fine gravel, 4-6 mm (ISO 14688 fine gravel 2-6.3 mm), quartz 2.65 g/cm^3, E ~ 50 GPa. A 5 mm quartz grain's
    # lowest elastic mode (2.65 c_s / (2 pi a), c_s ~ 4 km/s) is near 0.7 MHz, far above hearing, like a glass
    # shard's, so it has no modes: gravel and glass are both hard fragments of 0.1-0.2 g heard by their contact
    # clicks, told apart by the fill (gravel is heavier) and the contact (a round grain's is shorter, so brighter,
    # than a shard's edge: see glass).
    "gravel": MaterialModel(
        "gravel", "sphere", (0.0025,), _sphere_mass(0.005, 2650.0), 2650.0, 50e9, 0.25, 0.4, 0.6,
        mode_freqs=(), mode_t60=(), mode_jitter=0.0, click_gain=1.0,
    ),
    # Dried herbs (rubbed oregano): leaf flakes, bulk density ~0.15 g/cm^3, soft (E ~ 0.1 GPa): many and quiet,
    # rendered by the granular layer. A flake is a thin free plate, 3-6 mm across, 0.1 mm thick at 400 kg/m^3 (a leaf
    # mass per area of 40 g/m^2, at the thin end of the 12-560 g/m^2 measured on leaves, Niinemets 1999). Its Hertz
    # contact with the wall lasts about 40 us (0.8 mg at 0.3 m/s), which excites its bending modes up to about
    # 1 / (2 t_c) = 12 kHz; over the flakes' sizes (f ~ h / a^2) they make a band, 4.1 kHz at Q 0.78 for flakes of
    # 0.78 mg (``_flakes``). The physics leaves the size range open: it is chosen, as FILL_LOSS is, by linear probes
    # (benchmarks/paper_probes.py) of herbs against sugar on paper-protocol recordings at seed 7, checked at seed 8
    # (no figure is reported on either): the only range tried whose herbs it tells from sugar at under 0.9 on both
    # (0.86 / 0.88), as the paper hears herbs among its four hardest materials (0.88).
    "herbs": _of_flakes(
        MaterialModel(
            "herbs", "sphere", (0.0003,), 0.0, 400.0, 0.1e9, 0.3, 0.15, 0.8,  # grain mass 0.0: set by its flakes
            mode_freqs=(), mode_t60=(), mode_jitter=0.0, click_gain=0.0, granular=True,
        ),
        (0.003, 0.006), 0.0001, top_hz=12000.0,
    ),
    # The paper does not say which nuts; 30.1 g of edible nuts would fill ~50 cm^3, twice the capsule's
    # 22 cm^3, so these are steel M4 hex nuts (ISO 4032: 7 mm across flats, 3.2 mm high, ~0.8 g).
    # A nut's own ring modes lie far above hearing (a 5.5 mm steel ring: > 100 kHz); below 8 kHz it is heard by
    # its rigid-body click, as the coins (click_gain 1.0, tuned on the real clip's 4-8 kHz share).
    "nuts": MaterialModel(
        "nuts", "cylinder", (0.004, 0.0016), 0.8e-3, 7850.0, 200e9, 0.29, 0.5, 0.4,
        mode_freqs=(11800.0, 16200.0, 21000.0), mode_t60=(0.09, 0.07, 0.05), mode_jitter=0.03, click_gain=1.0,
    ),
    # Plastic beads, 6 mm polystyrene (1.05 g/cm^3, E = 3 GPa): light, bright, fast-damped ticks (tuned).
    "plastic": MaterialModel(
        "plastic", "sphere", (0.003,), _sphere_mass(0.006, 1050.0), 1050.0, 3e9, 0.35, 0.6, 0.4,
        mode_freqs=(5200.0, 8800.0, 13500.0), mode_t60=(0.008, 0.006, 0.004), mode_jitter=0.08,
        click_gain=0.6,
    ),
    # Long-grain rice: ~25 mg a grain (7 x 2 x 2 mm), 1.45 g/cm^3, E ~ 3.5 GPa (cereal grain literature);
    # a dry crisp tick with a resonance near 4-6 kHz (tuned).
    "rice": MaterialModel(
        "rice", "sphere", (0.0018,), 25e-6, 1450.0, 3.5e9, 0.3, 0.45, 0.5,
        mode_freqs=(4300.0, 6100.0, 9400.0), mode_t60=(0.006, 0.005, 0.004), mode_jitter=0.1, click_gain=0.7,
    ),
    # Sand: quartz grains, medium sand (Wentworth 0.25-0.5 mm, as sold for crafts), median 0.45 mm, 2.65 g/cm^3:
    # ~0.13 mg a grain; a hiss. Its grains overlap granulated sugar's in size (median 0.45 mm, sugar's 0.5), so the two
    # collide alike: the band of a grain's collisions follows its size, a little higher for stiffer quartz.
    "sand": MaterialModel(
        "sand", "sphere", (0.000225,), _sphere_mass(0.00045, 2650.0), 2650.0, 70e9, 0.17, 0.3, 0.6,
        mode_freqs=(), mode_t60=(), mode_jitter=0.0, click_gain=0.0, granular=True, grain_band=(5000.0, 1.1),
    ),
    # Pebbles ~12 mm, 2-3 g each (granite 2.7 g/cm^3): few, heavy, hard clacks.
    "stone": MaterialModel(
        "stone", "sphere", (0.006,), _sphere_mass(0.012, 2700.0), 2700.0, 60e9, 0.25, 0.45, 0.6,
        mode_freqs=(5400.0, 8900.0, 13100.0), mode_t60=(0.010, 0.008, 0.006), mode_jitter=0.2, click_gain=1.0,
    ),
    # Granulated sugar: sucrose crystals 0.3-0.7 mm (EU "fine" granulated sugar), 0.5 mm cubes, 1.59 g/cm^3,
    # ~0.2 mg each; a hiss close to sand's (its grains overlap medium sand's in size and mass).
    "sugar": MaterialModel(
        "sugar", "sphere", (0.00025,), 1590.0 * 0.0005**3, 1590.0, 30e9, 0.3, 0.3, 0.6,
        mode_freqs=(), mode_t60=(), mode_jitter=0.0, click_gain=0.0, granular=True, grain_band=(4600.0, 1.1),
    ),
}


@dataclass(frozen=True)
class Capsule:
    """One of the 30 capsules: ``id`` is ``"<material>-<sample>"`` with sample 1, 2 or 3."""

    id: str
    material: str
    weight_g: float

    @property
    def model(self) -> MaterialModel:
        return MATERIAL_MODELS[self.material]


CAPSULES: tuple[Capsule, ...] = tuple(
    Capsule(f"{material}-{sample + 1}", material, weight)
    for material in MATERIALS
    for sample, weight in enumerate(_FILL_WEIGHTS_G[material])
)
_BY_ID = {capsule.id: capsule for capsule in CAPSULES}


def get_capsule(capsule_or_id: Capsule | str) -> Capsule:
    """Return the capsule with this id (a :class:`Capsule` passes through); unknown ids list the valid ones."""
    if isinstance(capsule_or_id, Capsule):
        return capsule_or_id
    try:
        return _BY_ID[capsule_or_id]
    except (KeyError, TypeError):
        raise ValueError(
            f"unknown capsule {capsule_or_id!r}; valid ids: {', '.join(_BY_ID)}"
        ) from None
