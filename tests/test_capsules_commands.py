"""The capsules of the paper and the shake commands: contents, ids and bad input."""

import numpy as np
import pytest

from nico_shake_env import CAPSULES, MATERIALS, ShakeCommand, get_capsule
from nico_shake_env.capsules import FREE_PLATE_MODES, MATERIAL_MODELS, _flakes


def test_thirty_capsules_with_table_ii_weights():
    assert len(CAPSULES) == 30
    assert MATERIALS == ("coins", "glass", "gravel", "herbs", "nuts", "plastic", "rice", "sand", "stone", "sugar")
    assert [c.id for c in CAPSULES[:3]] == ["coins-1", "coins-2", "coins-3"]
    assert get_capsule("sugar-3").weight_g == 12.0
    assert get_capsule("coins-3").weight_g == 61.8
    mean = sum(c.weight_g for c in CAPSULES) / 30
    assert mean == pytest.approx(13.94, abs=0.01)  # Table II's avg column: 7.10, 13.79, 20.93


@pytest.mark.parametrize("material", MATERIALS)
def test_material_models_are_physical(material):
    m = MATERIAL_MODELS[material]
    assert 0 < m.restitution < 1 and m.friction > 0 and m.youngs_modulus > 1e7
    assert len(m.mode_freqs) == len(m.mode_t60)
    # Grain counts follow from the grain mass: a 1-cent coin is 2.3 g, 27 of them make coins-3.
    assert get_capsule(f"{material}-3").model.grain_count(get_capsule(f"{material}-3").weight_g) >= 1
    assert get_capsule("coins-3").model.grain_count(61.8) == 27


def test_herb_flakes_ring_as_free_plates():
    """A flake's modes follow a free plate's, f = lambda^2 / (2 pi a^2) h sqrt(E / 12 rho (1 - nu^2)): flakes half
    the size ring 4x higher, twice as thick 2x; a flake of one size rings at the geometric mean of Leissa's eight
    modes; a flake weighs rho h a^2."""
    def flakes(sides, thickness=1e-4):
        return _flakes(sides, thickness, 400.0, 0.1e9, 0.3, top_hz=1e9)

    mass, (centre, _) = flakes((0.004, 0.004))
    wave = 1e-4 * np.sqrt(0.1e9 / (12 * 400 * 0.91))
    assert centre == pytest.approx(np.exp(np.mean(np.log(FREE_PLATE_MODES))) / (2 * np.pi * 0.004**2) * wave, abs=5)
    assert mass == pytest.approx(400 * 1e-4 * 0.004**2)
    base = flakes((0.003, 0.006))[1][0]
    assert flakes((0.0015, 0.003))[1][0] == pytest.approx(4 * base, rel=0.01)
    assert flakes((0.003, 0.006), 2e-4)[1][0] == pytest.approx(2 * base, rel=0.01)
    assert MATERIAL_MODELS["herbs"].grain_band[0] < base  # the shipped band leaves out modes above 12 kHz


def test_unknown_capsule_lists_valid_ids():
    with pytest.raises(ValueError, match="unknown capsule 'gold-1'.*coins-1.*sugar-3"):
        get_capsule("gold-1")


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"angle_deg": -1}, "angle_deg"),
        ({"angle_deg": 91}, "angle_deg"),
        ({"frequency_hz": 0.2}, "frequency_hz"),
        ({"frequency_hz": float("nan")}, "frequency_hz"),
        ({"count": 0}, "count"),
        ({"count": 9}, "count"),
        ({"count": 1.5}, "count"),
        ({"angle_deg": "45"}, "angle_deg"),
    ],
)
def test_shake_command_out_of_range_names_field(kwargs, field):
    with pytest.raises(ValueError, match=rf"ShakeCommand\.{field} must be"):
        ShakeCommand(**kwargs)


def test_shake_command_duration():
    assert ShakeCommand(90, 2.0, 3).duration_s == 1.5
