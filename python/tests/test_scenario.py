"""intman.Scenario: presets, TOML files and scenario directories, fields changed from Python."""

import pytest

import intman
from conftest import intman_cli


def test_a_preset_loads_with_its_fields():
    sc = intman.Scenario.load("sim-2")
    assert sc.name == "sim-2" and sc.source.endswith("sim-2.toml")
    assert sc.duration_s == 300.0 and sc.plan_step_s == 1.0 and sc.length_m == 0.75
    assert isinstance(sc.lane_rates, dict) and all(isinstance(k, int) for k in sc.lane_rates)
    assert sc["timing.duration_s"] == sc.duration_s
    assert sc.to_dict()["robots"]["vmax_mps"] == sc.vmax_mps


def test_fields_change_and_are_checked():
    sc = intman.Scenario.load("sim-2")
    sc.duration_s = 120
    sc.vmax_mps = 1.2
    sc.lane_rates = {1: 0.1, 2: 0.05}
    sc["traffic.burst.period_s"] = 40.0
    assert (sc.duration_s, sc.vmax_mps, sc.lane_rates) == (120.0, 1.2, {1: 0.1, 2: 0.05})
    assert sc["traffic.burst.period_s"] == 40.0
    with pytest.raises(ValueError) as e:
        sc.plan_step_s = 0.7  # does not divide T_c
    assert "timing.plan_step_s" in str(e.value) and "\n" not in str(e.value)
    assert sc.plan_step_s == 1.0  # unchanged
    with pytest.raises(ValueError):
        sc.umin_mps2 = 1.0  # a braking bound is negative
    assert sc == sc.copy() and sc != intman.Scenario.load("sim-2")


def test_a_changed_field_set_back_is_the_same_scenario():
    a, b = intman.Scenario.load("sim-2"), intman.Scenario.load("sim-2")
    b.duration_s = 200.0
    b.duration_s = a.duration_s
    assert a == b and a.to_toml() == b.to_toml()


def test_a_toml_file_and_a_generated_directory_load(tmp_path, intman_exe):
    sc = intman.Scenario.load("sim-2")
    sc.update(duration_s=40.0, warmup_s=5.0)
    path = tmp_path / "short.toml"
    path.write_text(sc.to_toml())
    assert intman.Scenario.load(path) == intman.Scenario.load(str(path))
    assert intman.Scenario.load(path).duration_s == 40.0
    intman_cli("scenario", "generate", "--scenario", str(path), "--rates", "0.1", "--seeds", "3",
               "--out", str(tmp_path / "grid"))
    (directory,) = [p for p in (tmp_path / "grid").iterdir() if p.is_dir()]
    generated = intman.Scenario.load(directory)
    assert generated.routes.endswith(".rou.xml")
    r = intman.run(generated, world="kinematic")
    assert r.summary["scenario"] == generated.name and len(r.robots) > 0


def test_a_string_field_takes_any_unicode_text(tmp_path):
    # A character outside the BMP (an emoji) is no JSON surrogate pair, which
    # TOML rejects; quotes, backslashes, tabs and DEL are escaped.
    text = 'robots \U0001F916 at a crossing: "é" \\ \t and a DEL \x7f'
    sc = intman.Scenario.load("sim-2")
    sc.description = text
    sc.update({"name": "sim-2-\U0001F916"})
    assert sc.description == text and sc.name == "sim-2-\U0001F916"
    (tmp_path / "s.toml").write_text(sc.to_toml(), encoding="utf-8")
    assert intman.Scenario.load(tmp_path / "s.toml").description == text
