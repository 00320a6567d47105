import dataclasses

import pytest

from gear_rig.core import config
from gear_rig.core.errors import ConfigError


def test_modal_test_preset_loads_with_the_papers_numbers(preset):
    cfg = config.load(preset("modal_test"))
    b = cfg.pinion
    assert b.shaft.lengths == (0.3, 0.3) and b.shaft.radii == (0.01, 0.01)
    assert b.shaft.nodes == 30 and b.rim.nodes == 50
    assert (b.web.radial_elements, b.web.circumferential_elements) == (10, 30)
    assert b.web.thickness == 0.005 and b.web.outer_radius == 0.1875
    assert [s.type for s in b.supports] == ["clamped", "clamped"]
    assert cfg.materials["steel"] == config.Material(2.1e11, 7800.0, 0.3)
    assert config.web_inner_radius(cfg.pinion) == 0.01


def test_config_is_frozen(preset):
    cfg = config.load(preset("modal_test"))
    with pytest.raises(dataclasses.FrozenInstanceError):
        cfg.pinion.web.thickness = 1.0


def test_overrides_reach_scalars_list_items_whole_lists_and_new_materials(preset):
    cfg = config.load(preset("modal_test"), [
        "pinion.web.thickness=0.01", "pinion.shaft.radii.1=0.012",
        "pinion.shaft.lengths=[0.2, 0.4]", "materials.soft={E: 7.0e10, rho: 2700, nu: 0.33}",
        "pinion.rim.material=soft"])
    assert cfg.pinion.web.thickness == 0.01
    assert cfg.pinion.shaft.radii == (0.01, 0.012)
    assert cfg.pinion.shaft.lengths == (0.2, 0.4)
    assert cfg.material(cfg.pinion.rim.material).E == 7.0e10


@pytest.mark.parametrize("override, words", [
    (["pinion.shaft.radii.0=-0.01"], ["pinion.shaft.radii.0", "-0.01", "> 0"]),
    (["pinion.web.thickness=0"], ["pinion.web.thickness", "0", "> 0"]),
    (["pinion.web.outer_radius=0.005"], ["pinion.web.outer_radius", "0.005", "inner radius"]),
    (["pinion.shaft.nodes=2"], ["pinion.shaft.nodes", "2", ">= 3"]),
    (["pinion.rim.nodes=3"], ["pinion.rim.nodes", "3", ">= 6"]),
    (["pinion.shaft.nodes=many"], ["pinion.shaft.nodes", "many", "whole number"]),
    (["pinion.web.thickness=thin"], ["pinion.web.thickness", "thin", "not a number"]),
    (["pinion.web.colour=red"], ["pinion.web.colour", "unknown field", "thickness"]),
    (["materials.steel.nu=0.7"], ["materials.steel.nu", "0.7", "< 0.5"]),
    (["pinion.rim.material=gold"], ["pinion.rim.material", "gold", "steel"]),
    (["pinion.supports.0.type=glued"], ["pinion.supports.0.type", "glued", "clamped"]),
    (["pinion.shaft.radii=[0.01]"], ["pinion.shaft.radii", "one radius per"]),
    (["pinion.web.thickness=.nan"], ["pinion.web.thickness", "finite"]),
    (["pinion.shaft.radii.5=0.1"], ["pinion.shaft.radii.5", "0..1"]),
])
def test_bad_values_name_field_value_and_what_is_allowed(preset, override, words):
    with pytest.raises(ConfigError) as exc:
        config.load(preset("modal_test"), override)
    for w in words:
        assert w in str(exc.value)


def test_missing_field_is_named(preset, tmp_path):
    text = preset("modal_test").read_text().replace("    thickness: 0.005\n", "")
    p = tmp_path / "c.yaml"
    p.write_text(text)
    with pytest.raises(ConfigError, match=r"pinion\.web\.thickness: missing"):
        config.load(p)


def test_missing_file_and_bad_yaml(tmp_path):
    with pytest.raises(ConfigError, match="not found"):
        config.load(tmp_path / "nope.yaml")
    bad = tmp_path / "bad.yaml"
    bad.write_text("pinion: [1, 2\n")
    with pytest.raises(ConfigError, match="not valid YAML"):
        config.load(bad)
    scalar = tmp_path / "scalar.yaml"
    scalar.write_text("42\n")
    with pytest.raises(ConfigError, match="not a mapping"):
        config.load(scalar)


def test_override_syntax_errors(preset):
    with pytest.raises(ConfigError, match="key.path=value"):
        config.load(preset("modal_test"), ["pinion.web.thickness"])
    with pytest.raises(ConfigError, match="is a value"):
        config.load(preset("modal_test"), ["name.x=1"])


def test_to_dict_round_trips(preset):
    cfg = config.load(preset("modal_test"))
    assert config.from_dict(config.to_dict(cfg)) == cfg
