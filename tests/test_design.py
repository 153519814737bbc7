"""Design description: loading, units, validation messages, round trip."""

import math

import pytest

from flapmech.aerodynamics.sectional import optimal_angle_of_attack
from flapmech.design import design_from_dict, design_to_toml, field_table, load_design, save_design
from flapmech.errors import InputError


def test_default_design_locks_at_its_models_design_angle(design):
    """psi* = 90 deg - alpha* of the design's own aerodynamic model (Sec. II-B; the mission's "auto")."""
    assert design.springs.lock_angle_rad == pytest.approx(math.pi / 2 - optimal_angle_of_attack(design.aero.model))


def test_units_are_converted_at_load():
    d = design_from_dict({"wing": {"span_m": "150 mm", "chord_m": "3 cm", "mass_model": "total",
                                   "wing_mass_kg": "0.6 g"},
                          "springs": {"lock_angle_rad": "30 deg"}, "drive": {"frequency_hz": "0.6 kHz"}})
    assert d.wing.span_m == pytest.approx(0.15)
    assert d.wing.chord_m == pytest.approx(0.03)
    assert d.wing.wing_mass_kg == pytest.approx(6e-4)
    assert d.springs.lock_angle_rad == pytest.approx(math.pi / 6)
    assert d.drive.frequency_hz == pytest.approx(600)


def test_toml_round_trip(tmp_path, design):
    p = save_design(design, tmp_path / "d.toml")
    assert load_design(p) == design
    d2 = design.replace(wing=dict(planform="elliptical", mass_model="total", wing_mass_kg=3e-4),
                        springs=dict(lock_law="hinge", K_f2_Nm_per_rad3=0.01))
    p2 = tmp_path / "d2.toml"
    p2.write_text(design_to_toml(d2))
    assert load_design(p2) == d2


@pytest.mark.parametrize("data, key, words", [
    ({"wing": {"span_m": -0.1}}, "wing.span_m", "allowed (0"),
    ({"wing": {"span_m": "12 kg"}}, "wing.span_m", "wrong unit"),
    ({"wing": {"spam": 1}}, "wing.spam", "unknown key"),
    ({"springs": {"lock_angle_rad": "95 deg"}}, "springs.lock_angle_rad", "allowed (0, 1.5708)"),
    ({"springs": {"lock_angle_rad": 0}}, "springs.lock_angle_rad", "out of range"),
    ({"aero": {"n_strips": 0}}, "aero.n_strips", "allowed [1, 2000]"),
    ({"aero": {"n_strips": 2.5}}, "aero.n_strips", "out of range"),
    ({"wing": {"chord_m": float("nan")}}, "wing.chord_m", "allowed"),
    ({"wing": {"mass_model": "total", "wing_mass_kg": -1}}, "wing.wing_mass_kg", "out of range"),
    ({"wing": {"mass_model": "total"}}, "wing.wing_mass_kg", "needs wing_mass_kg"),
    ({"wing": {"mass_model": "inertia", "wing_mass_kg": 1e-4}}, "wing.com_chord_offset_m", "needs"),
    ({"wing": {"planform": "square"}}, "wing.planform", "one of 'rectangular'"),
    ({"aero": {"model": "xfoil"}}, "aero.model", "one of"),
    ({"wings": {}}, "wings", "unknown section"),
])
def test_bad_designs_are_refused_with_one_line(data, key, words):
    with pytest.raises(InputError) as err:
        design_from_dict(data, source="my.toml")
    msg = str(err.value)
    assert "\n" not in msg
    assert msg.startswith("my.toml: " + key), msg
    assert words in msg, msg


def test_load_design_names_file_and_key(tmp_path):
    p = tmp_path / "bad.toml"
    p.write_text('[wing]\nspan_m = "-3 mm"\n')
    with pytest.raises(InputError, match=r"bad.toml: wing.span_m: .*out of range"):
        load_design(p)
    p.write_text("[wing\nspan_m = 1\n")
    with pytest.raises(InputError, match="malformed TOML"):
        load_design(p)
    with pytest.raises(InputError, match="file not found"):
        load_design(tmp_path / "missing.toml")


def test_replace_refuses_unknown_fields(design):
    with pytest.raises(InputError, match="unknown key"):
        design.replace(wing=dict(spann_m=0.1))
    with pytest.raises(InputError, match="out of range"):
        design.replace(wing=dict(span_m=-1.0))


def test_every_field_is_documented():
    for sec in ("environment", "wing", "springs", "drive", "aero"):
        for row in field_table(sec):
            assert row["doc"], f"{sec}.{row['name']} has no documentation"
            assert row["allowed"]


def test_written_file_is_tidy_and_reads_back(tmp_path, design):
    """A value that is a short decimal but for floating-point rounding (an optimizer's 160 mm bound
    scaled and unscaled) is written short; the file reads back to it within those last bits."""
    import re

    up2 = math.nextafter(math.nextafter(0.05, 1.0), 1.0)
    noisy = design.replace(wing=dict(span_m=math.nextafter(0.16, 0.0), chord_m=up2),
                           springs=dict(K_f1_Nm_per_rad=0.1 + 0.2 - 0.27))
    assert noisy.wing.span_m != 0.16 and noisy.wing.chord_m != 0.05  # really off in the last bits
    text = design_to_toml(noisy)
    assert 'span_m = "160 mm"' in text and 'chord_m = "50 mm"' in text
    values = [ln.split("#")[0] for ln in text.splitlines() if "=" in ln and not ln.startswith("name")]
    long = [v for v in values if re.search(r"\d{13,}", v)]
    assert not long, long
    p = tmp_path / "noisy.toml"
    p.write_text(text)
    back = load_design(p)
    for sec, field in (("wing", "span_m"), ("wing", "chord_m"), ("springs", "K_f1_Nm_per_rad")):
        a, b = getattr(getattr(back, sec), field), getattr(getattr(noisy, sec), field)
        assert abs(a - b) <= 16 * math.ulp(b), field
