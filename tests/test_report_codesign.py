"""The report section "ideal-drive design vs co-designed vehicle" (report/codesign.py, issue 12).

The section's numbers must be those of a direct solve of each vehicle, assembled here by hand
from its parts (design, motor preset with its gear ratio, linkage, flywheel), and the weights
those of the mission's mass budget with the wings and the flywheel. Physics: the paper's
ideal-drive design (optimized for a constant-speed sinusoid at the motor's peak power), switched
on from rest on the coupled drive train, runs away to the fast point far above its resonance and
does not lift its vehicle; at its resonance it would.
"""

from __future__ import annotations

import dataclasses
import json

import matplotlib
import pytest

matplotlib.use("Agg")

from flapmech import drivetrain_steady_state  # noqa: E402
from flapmech.errors import InputError  # noqa: E402
from flapmech.report import codesign as cd  # noqa: E402
from flapmech.report.html import Page  # noqa: E402
from flapmech.vehicle import default_vehicle  # noqa: E402


@pytest.fixture(scope="module")
def ideal_design():
    from flapmech.optimize import paper_designs

    return paper_designs()["peak-power"]


@pytest.fixture(scope="module")
def built(ideal_design, tmp_path_factory):
    from flapmech.report.figures import save

    out = tmp_path_factory.mktemp("codesign")
    page = Page("test")
    ideal = cd.vehicle_for_design(ideal_design, default_vehicle())
    co = cd.stand_in_codesigned_vehicle()
    sec, cmp = cd.codesign_section(page, lambda fig, name: save(fig, out, name), ideal, co,
                                   codesigned_is_stand_in=True)
    return dict(page=page, sec=sec, cmp=cmp, out=out, ideal=ideal, co=co, html=page.render())


def _by_hand(design, gear_ratio=None, flywheel=0.0, start="rest"):
    from flapmech.actuator.linkage import synthesize_double_fourbar
    from flapmech.actuator.motor import load_motor

    motor = load_motor("kp00")
    if gear_ratio is not None:
        motor = dataclasses.replace(motor, gear_ratio=gear_ratio)
    return drivetrain_steady_state(design, motor, synthesize_double_fourbar(), flywheel_inertia_kg_m2=flywheel,
                                   start=start)


def _weight_by_hand(design, flywheel_mass_kg=0.0):
    from flapmech.dynamics.model import Oscillator
    from flapmech.optimize.mission import default_mission

    wing = Oscillator.from_design(design).mass.mass_kg
    return (default_mission().vehicle.mass_kg(wing) + flywheel_mass_kg) * design.environment.gravity_m_s2


def test_the_section_builds_with_its_table_figure_and_stand_in_note(built):
    html = built["html"]
    assert "id='codesign'" in html
    assert html.count("<table") == 1 and "<img" in html
    assert "stand-in" in html
    assert (built["out"] / "codesign-drivetrain.png").stat().st_size > 10_000
    assert (built["out"] / "codesign-drivetrain.svg").is_file()
    s = built["page"].summary["codesign"]
    assert s["codesigned_is_stand_in"] is True
    assert list(s)[1:] == [c[0] for c in cd.CASES]
    json.dumps(built["page"].summary, allow_nan=False)


def test_the_numbers_are_a_direct_solve_of_each_vehicle(built, ideal_design):
    s = built["page"].summary["codesign"]
    direct = {"ideal_from_rest": _by_hand(ideal_design),
              "ideal_resonant": _by_hand(ideal_design, start="resonant"),
              "codesigned_from_rest": _by_hand(default_vehicle().design, gear_ratio=35.0, flywheel=6e-8)}
    for key, ss in direct.items():
        row = s[key]
        assert ss.converged and row["converged"] is True
        assert row["start"] == ss.start
        for name, value in (("mean_crank_speed_hz", ss.mean_crank_speed_hz), ("total_lift_N", ss.total_mean_lift_N),
                            ("speed_ripple", ss.speed_ripple), ("electrical_power_W", ss.electrical_power_W),
                            ("peak_current_A", ss.peak_current_A),
                            ("flap_amplitude_deg", max(ss.left.flap_amplitude_deg, ss.right.flap_amplitude_deg))):
            assert row[name] == pytest.approx(value, rel=1e-6), (key, name)
    ideal_w = _weight_by_hand(ideal_design)
    co_w = _weight_by_hand(default_vehicle().design, flywheel_mass_kg=1.2e-3)  # the 6e-8 kg m^2 steel disc
    for key, w in (("ideal_from_rest", ideal_w), ("ideal_resonant", ideal_w), ("codesigned_from_rest", co_w)):
        assert s[key]["vehicle_weight_N"] == pytest.approx(w, rel=1e-9)
        assert s[key]["lift_to_weight"] == pytest.approx(s[key]["total_lift_N"] / w, rel=1e-9)
        assert sum(s[key]["mass_budget_kg"].values()) * 9.81 == pytest.approx(w, rel=1e-9)
    assert s["ideal_from_rest"]["gear_ratio"] == 25.0 and s["codesigned_from_rest"]["gear_ratio"] == 35.0
    assert s["ideal_from_rest"]["flywheel_inertia_kg_m2"] == 0.0
    assert s["codesigned_from_rest"]["flywheel_mass_kg"] == pytest.approx(1.2e-3, rel=1e-12)


def test_the_ideal_drive_design_from_rest_runs_to_the_fast_low_lift_point(built):
    c = built["cmp"]
    rest, res, co = c["ideal_from_rest"], c["ideal_resonant"], c["codesigned_from_rest"]
    # designed for the motor's peak-power crank speed (9.2 Hz, Fig. 9): its resonance is there ...
    assert res.steady.mean_crank_speed_hz == pytest.approx(9.2, rel=0.05)
    assert res.lift_to_weight > 1.0
    # ... but from rest it runs away nearly to the no-load speed, hardly flapping, lifting a tenth of its weight
    assert rest.steady.mean_crank_speed_hz > 1.7 * res.steady.mean_crank_speed_hz
    assert rest.lift_to_weight < 0.15 and rest.flap_amplitude_deg < 20.0
    # the stand-in for the co-design reaches its resonance from rest and lifts its heavier vehicle
    assert co.steady.mean_crank_speed_hz == pytest.approx(9.0, abs=0.02)
    assert co.lift_to_weight > 1.1 and co.steady.speed_ripple < 0.10
    assert "does not lift" in built["html"]


def test_vehicle_for_design_takes_the_template_drive_train_without_a_flywheel(ideal_design):
    template = cd.stand_in_codesigned_vehicle()  # has a flywheel and gear ratio 35
    v = cd.vehicle_for_design(ideal_design, template)
    assert v.design == ideal_design and v.name == ideal_design.name
    assert v.flywheel_inertia_kg_m2 == 0.0 and v.flywheel_mass_kg == 0.0
    for sec in ("motor", "supply", "linkage", "startup"):
        assert getattr(v, sec) == getattr(template, sec)
    assert cd.vehicle_for_design(ideal_design).motor == default_vehicle().motor


def test_plot_draws_on_the_axes_given(built):
    from matplotlib.figure import Figure

    fig = Figure()
    axes = fig.subplots(2, 1)
    assert built["cmp"].plot(ax=axes) is fig
    assert len(axes[0].lines) == 3 and len(axes[1].lines) == 5  # three cases, and two vehicles' weights


def test_a_design_where_a_vehicle_belongs_is_refused(ideal_design):
    with pytest.raises(InputError, match="must be a Vehicle"):
        cd.compare_ideal_and_codesigned(ideal_design, default_vehicle())
