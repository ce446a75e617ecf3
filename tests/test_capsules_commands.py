"""The capsules of the paper and the shake commands: contents, ids and bad input."""

import pytest

from nico_shake_env import CAPSULES, MATERIALS, ShakeCommand, get_capsule
from nico_shake_env.capsules import MATERIAL_MODELS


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
