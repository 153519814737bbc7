"""The report section "ideal-drive design vs co-designed vehicle" (report/codesign.py).

The section's numbers must be those of a direct solve of each vehicle (the ideal-drive design's
assembled here by hand from the motor preset and the default linkage), the co-designed column
exactly what ``flapmech optimize --drive coupled --json`` reports, and the weights those of the
built mass budget (``build_vehicle`` at the vehicle's design operating point, plus the flywheel).
Physics: the paper's ideal-drive design (optimized for a constant-speed sinusoid at the motor's
peak power), switched on from rest on the coupled drive train, runs away to the fast point far
above its resonance and does not lift its vehicle; at its resonance it would. The co-design of
the default mission (``default_codesign``, ~30 s once per process) is shared with the report test.
"""

from __future__ import annotations

import json

import matplotlib
import pytest

matplotlib.use("Agg")

from flapmech import drivetrain_steady_state  # noqa: E402
from flapmech.errors import InputError  # noqa: E402
from flapmech.report import codesign as cd  # noqa: E402
from flapmech.report.html import Page  # noqa: E402
from flapmech.solvers.drivetrain import Rest, start_from  # noqa: E402
from flapmech.vehicle import VehicleParts, default_vehicle  # noqa: E402


@pytest.fixture(scope="module")
def ideal_design():
    from flapmech.optimize import paper_designs

    return paper_designs()["peak-power"]


@pytest.fixture(scope="module")
def result():
    return cd.default_codesign()  # the co-design of the default mission, ~30 s once per process


@pytest.fixture(scope="module")
def built(ideal_design, result, tmp_path_factory):
    from flapmech.report.figures import save

    out = tmp_path_factory.mktemp("codesign")
    page = Page("test")
    ideal = cd.vehicle_for_design(ideal_design, default_vehicle())
    sec, cmp = cd.codesign_section(page, lambda fig, name: save(fig, out, name), ideal, result.vehicle,
                                   mission=result.mission, note_html="a note")
    return dict(page=page, sec=sec, cmp=cmp, out=out, ideal=ideal, html=page.render())


def _by_hand(design, start="rest"):
    """The drive train assembled from the motor preset and the default vehicle's linkage, written out
    (the synthesized one to 0.1 nm, tests/test_vehicle.py; the built parts are chosen from catalogues,
    a choice that a difference in the last digits of the loads can flip)."""
    from flapmech.actuator.motor import load_motor

    return drivetrain_steady_state(VehicleParts(design, load_motor("kp00"), default_vehicle().linkage.double_fourbar()),
                                   start=start_from(start))


def _built_weight_by_hand(steady, mission):
    from flapmech.build.package import BuildRules, build_vehicle

    cd_ = mission.codesign
    rules = BuildRules(pin_diameter_m=cd_.pin_diameter_m, shaft_diameter_m=cd_.shaft_diameter_m,
                       link_thickness_m=cd_.link_thickness_m, fittings=False)  # as the co-design weighs
    pkg = build_vehicle(steady=steady, mission=mission, rules=rules)
    return pkg.budget.total_mass_kg * steady.design.environment.gravity_m_s2


def test_the_section_builds_with_its_table_figure_and_note(built):
    html = built["html"]
    assert "id='codesign'" in html
    assert html.count("<table") == 1 and "<img" in html and "a note" in html
    assert (built["out"] / "codesign-drivetrain.png").stat().st_size > 10_000
    assert (built["out"] / "codesign-drivetrain.svg").is_file()
    s = built["page"].summary["codesign"]
    assert list(s) == [c[0] for c in cd.CASES]
    json.dumps(built["page"].summary, allow_nan=False)


def test_the_numbers_are_a_direct_solve_of_each_vehicle(built, ideal_design, result):
    s = built["page"].summary["codesign"]
    co = result.vehicle
    direct = {"ideal_from_rest": _by_hand(ideal_design),
              "ideal_resonant": _by_hand(ideal_design, start="resonant"),
              "codesigned_from_rest": drivetrain_steady_state(co.parts(), start=Rest())}
    for key, ss in direct.items():
        row = s[key]
        assert ss.converged and row["converged"] is True
        assert row["start"] == ss.start
        for name, value in (("mean_crank_speed_hz", ss.mean_crank_speed_hz), ("total_lift_N", ss.total_lift_N),
                            ("speed_ripple", ss.speed_ripple), ("electrical_power_W", ss.electrical_power_W),
                            ("max_current_A", ss.max_current_A),
                            ("flap_amplitude_deg", max(ss.left.flap_amplitude_deg, ss.right.flap_amplitude_deg))):
            assert row[name] == pytest.approx(value, rel=1e-6), (key, name)
    # the co-designed column is what `flapmech optimize --drive coupled --json` reports
    d = result.to_dict()
    row = s["codesigned_from_rest"]
    for name in ("total_lift_N", "vehicle_weight_N", "lift_to_weight", "mean_crank_speed_hz", "speed_ripple",
                 "gear_ratio", "flywheel_inertia_kg_m2", "flywheel_mass_kg"):
        assert row[name] == pytest.approx(d[name], rel=1e-9), name
    assert row["mass_budget_kg"] == pytest.approx(d["mass_budget_kg"], rel=1e-12)
    # the ideal-drive design weighed as built for its resonance, by hand: no flywheel
    w = _built_weight_by_hand(direct["ideal_resonant"], result.mission)
    for key in ("ideal_from_rest", "ideal_resonant"):
        assert s[key]["vehicle_weight_N"] == pytest.approx(w, rel=1e-9)
        assert s[key]["lift_to_weight"] == pytest.approx(s[key]["total_lift_N"] / w, rel=1e-9)
        assert s[key]["gear_ratio"] == 25.0 and s[key]["flywheel_inertia_kg_m2"] == 0.0
    assert row["vehicle_weight_N"] == pytest.approx(
        _built_weight_by_hand(direct["codesigned_from_rest"], result.mission)
        + co.flywheel_mass_kg * co.environment.gravity_m_s2, rel=1e-9)


def test_the_ideal_drive_design_from_rest_runs_to_the_fast_low_lift_point(built):
    c = built["cmp"]
    rest, res, co = c["ideal_from_rest"], c["ideal_resonant"], c["codesigned_from_rest"]
    # designed for the motor's peak-power crank speed (9.2 Hz, Fig. 9): its resonance is there ...
    assert res.steady.mean_crank_speed_hz == pytest.approx(9.2, rel=0.05)
    assert res.lift_to_weight > 1.0
    # ... but from rest it runs away nearly to the no-load speed, hardly flapping, lifting a tenth of its weight
    assert rest.steady.mean_crank_speed_hz > 1.7 * res.steady.mean_crank_speed_hz
    assert rest.lift_to_weight < 0.15 and rest.flap_amplitude_deg < 20.0
    # the co-designed vehicle reaches a resonant point from rest and lifts 1.1 x its weight, ripple <= 10 %
    assert co.steady.mean_crank_speed_hz < 1.2 * res.steady.mean_crank_speed_hz
    assert co.lift_to_weight >= 1.1 and co.steady.speed_ripple <= 0.10 + 1e-9
    assert "does not lift" in built["html"]


def test_vehicle_for_design_takes_the_template_drive_train_without_a_flywheel(ideal_design, result):
    template = result.vehicle  # a flywheel, another gear ratio and linkage
    assert template.flywheel_inertia_kg_m2 > 0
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
