"""Every requested point characterized, honest verdicts, and hostile input refused in one line.

The sweep: where the default wing has no period-1 orbit (it grazes its lock near 8.5 Hz) its row
is the subharmonic orbit or the aperiodic motion it settles on. The optimizer: an infeasible
mission exits 1 naming what binds, the bounds it is pressed against and what would relax it;
operating points past 90 deg or above the actuator's power share are warned of. Bad input: a
damaged study journal, a pathologically nested TOML, a range option of the wrong dimension and
mass allowances that contradict each other.
"""

from __future__ import annotations

import csv
import json
import math
import types

import numpy as np
import pytest

import flapmech
from flapmech.explore import load_study, run_study
from flapmech.explore.journal import journal_path, read_journal
from flapmech.explore.schedulers import Serial
from helpers import assert_one_line_error

# the README sweep's grid points (np.linspace(7, 12, 100)[30:32]): aperiodic, then period 3
APERIODIC_HZ, PERIOD3_HZ = 7 + 30 * 5 / 99, 7 + 31 * 5 / 99


@pytest.fixture(scope="module")
def graze_response():
    """The default wing's response over 8.4 Hz and the two README frequencies near the graze."""
    return flapmech.frequency_response(flapmech.default_design(), [8.4, APERIODIC_HZ, PERIOD3_HZ])


def test_period3_frequency_gets_a_period3_row(graze_response, tmp_path):
    fr = graze_response
    assert fr.converged, fr.message  # every point characterized: no solver failure
    assert len(fr.failed_frequencies_hz) == 0
    by_f = {round(m.frequency_hz, 9): m for m in fr.settled}
    m3 = by_f[round(PERIOD3_HZ, 9)]
    assert m3.periods == 3 and m3.stable and m3.floquet_max_abs < 1
    # the CSV row says so, and reads back as the same numbers
    fr.to_csv(tmp_path / "fr.csv")
    with open(tmp_path / "fr.csv") as fh:
        rows = list(csv.DictReader(fh))
    row = [r for r in rows if math.isclose(float(r["frequency_hz"]), PERIOD3_HZ, rel_tol=1e-9)]
    assert len(row) == 1 and row[0]["periods"] == "3" and row[0]["converged"] == "1"
    assert float(row[0]["mean_lift_N"]) == pytest.approx(m3.mean_lift_N, rel=1e-9)
    assert [r["periods"] for r in rows].count("aperiodic") == 1
    # an independent integration: the wing switched on from rest settles on the same orbit, its
    # largest flapping angle repeating every third period (not every period), its lift that of the orbit
    from flapmech.solvers.simulate import simulate

    sim = simulate(flapmech.default_design(), PERIOD3_HZ, cycles=300)
    T = 1.0 / PERIOD3_HZ
    peaks = []
    for k in range(9, 0, -1):
        m = (sim.t >= sim.t[-1] - k * T) & (sim.t < sim.t[-1] - (k - 1) * T)
        peaks.append(np.degrees(np.abs(sim.theta_rad[m]).max()))
    peaks = np.array(peaks)
    assert np.allclose(peaks[3:], peaks[:-3], atol=2e-3) and np.ptp(peaks) > 5e-3
    last3 = sim.t >= sim.t[-1] - 3 * T - 1e-12
    lift3 = np.trapezoid(sim.lift_N[last3], sim.t[last3]) / (sim.t[last3][-1] - sim.t[last3][0])
    assert lift3 == pytest.approx(m3.mean_lift_N, rel=3e-3)
    assert max(peaks) == pytest.approx(m3.flap_amplitude_deg, abs=0.05)


def test_aperiodic_frequency_is_marked_with_its_march_means(graze_response):
    m = {round(x.frequency_hz, 9): x for x in graze_response.settled}[round(APERIODIC_HZ, 9)]
    assert m.aperiodic and m.to_dict()["periods"] == "aperiodic" and not m.stable
    assert math.isnan(m.floquet_max_abs)
    # the march's means lie between its neighbours' (the motion is a wobble about the same orbit)
    lifts = [x.mean_lift_N for x in graze_response.settled if not x.aperiodic]
    below = graze_response.mean_lift_N[np.isclose(graze_response.frequency_hz, 8.4)][0]
    assert below < m.mean_lift_N < max(lifts) * 1.02
    assert 60 < m.flap_amplitude_deg < 90
    d = graze_response.to_dict()
    assert {s["periods"] for s in d["settled"]} == {3, "aperiodic"}


def test_figure_marks_subharmonic_and_aperiodic_points(graze_response):
    fig = graze_response.plot()
    legend = fig.axes[0].get_legend()
    labels = [t.get_text() for t in legend.get_texts()]
    assert "subharmonic orbit (period 3)" in labels and "aperiodic (march)" in labels
    markers = {ln.get_marker() for ln in fig.axes[0].get_lines()}
    assert {"D", "^"} <= markers


# --------------------------------------------------------------------------------------------
# Verdicts
# --------------------------------------------------------------------------------------------

PAYLOAD_10G = 'name = "payload-10g"\n[vehicle]\npayload_mass_kg = "10 g"\n[search]\nmethod = "iterative"\n'


def test_infeasible_optimization_exits_1_naming_what_binds(cli, tmp_path):
    mission = tmp_path / "m.toml"
    mission.write_text(PAYLOAD_10G)
    rc, out, err = cli("optimize", str(mission), "--out", str(tmp_path / "d.toml"), "--json")
    assert rc == 1, err
    d = json.loads(out)
    assert d["feasible"] is False and d["binding"] == "lift"
    # 10 g more is lifted by no wing within the bounds: the lift falls short, independently of the verdict
    assert d["total_lift_N"] < d["vehicle_weight_N"]
    assert "span at its 160 mm upper bound" in d["bounds_active"]
    assert d["span_m"] == pytest.approx(0.160, rel=1e-3)
    assert "payload" in d["relax"] and "span above 160 mm" in d["relax"]
    line = [ln for ln in err.splitlines() if "not feasible" in ln]
    assert len(line) == 1 and "lift binds" in line[0] and "span at its 160 mm upper bound" in line[0]
    assert (tmp_path / "d.toml").exists()  # the best design is still written


def test_binding_is_the_requirement_missed_most_in_normalized_terms():
    """Lift / weight 0.844 binds, not the amplitude's curvature with its peak 1.09 % off (0.59 %
    beyond the tolerance): a raw curvature violation of 0.5 is not comparable to a lift fraction."""
    from flapmech.optimize.optimizer import _why
    from flapmech.optimize.problem import Problem

    p = Problem.create(flapmech.optimize.default_mission(), "peak-power")
    a = types.SimpleNamespace(ok=True, values={"lock_angle_rad": math.radians(60)}, max_rotation_deg=60.0)
    viol = dict(peak=0.0059, peak_is_maximum=0.5, power=0.0, lift=1 - 0.844, rotation=0.0)
    name, text = _why(p, a, viol, total=0.844, weight=1.0, power1=0.75, offset=0.0109, dl=0.0, dp=0.0)
    assert name == "lift" and "0.844" in text
    # ... while a peak far from the crank speed (none within the 6 % window) does bind over a small deficit
    viol.update(lift=0.01)
    assert _why(p, a, viol, total=0.99, weight=1.0, power1=0.75, offset=math.inf, dl=0.0, dp=0.0)[0] in (
        "peak", "peak_is_maximum")


@pytest.fixture(scope="module")
def colliding_design(tmp_path_factory):
    """The default wing driven at 42 deg instead of 30: it flaps past 90 deg and draws 1.3 W."""
    path = tmp_path_factory.mktemp("collide") / "big.toml"
    d = flapmech.default_design()
    flapmech.save_design(d.replace(name="big", drive=dict(amplitude_rad=math.radians(42))), path)
    return path


@pytest.mark.parametrize("command", ["steady", "simulate"])
def test_warnings_past_90_deg_and_above_the_power_share(cli, colliding_design, command):
    from flapmech.optimize.problem import default_power_share_W

    rc, out, err = cli(command, str(colliding_design), "--json")
    assert rc == 0, err
    d = json.loads(out)
    assert d["flap_amplitude_deg"] > 90 and d["mean_input_power_W"] > default_power_share_W()
    assert any("past 90 deg" in w for w in d["warnings"]) and any("share" in w for w in d["warnings"])
    rc, out, err = cli(command, str(colliding_design))
    assert rc == 0 and err.count("flapmech: warning:") == 2 and "collide" in err


def test_the_default_wing_warns_of_nothing(cli):
    rc, out, err = cli("steady", "--json")
    d = json.loads(out)
    assert rc == 0 and d["flap_amplitude_deg"] < 90 and d["warnings"] == []


# --------------------------------------------------------------------------------------------
# Bad input
# --------------------------------------------------------------------------------------------

STUDY = """
base = "base.toml"
[parameters]
wing.span_m = {min = "120 mm", max = "140 mm", n = 3}
[compute]
kind = "steady"
frequency_hz = "9.2 Hz"
"""


def test_corrupted_journal_lines_are_reported_and_recomputed(cli, tmp_path, hand_design):
    flapmech.save_design(hand_design.replace(aero=dict(n_strips=8)), tmp_path / "base.toml")
    (tmp_path / "s.toml").write_text(STUDY)
    out = tmp_path / "r.nc"
    study = load_study(tmp_path / "s.toml")
    ref = run_study(study, out, scheduler=Serial()).dataset
    jp = journal_path(out)
    lines = jp.read_text().splitlines()
    header, recs = read_journal(jp)
    assert len(recs) == 3
    bad_type = dict(recs[1], flap_amplitude_deg="77 deg")  # a hand edit: a string where a number was
    lines[1] = '{"id": 0, "flap_ampl'  # torn mid-file
    lines[2] = json.dumps(bad_type)
    lines.append(json.dumps(dict(recs[2], id=99)))  # not a point of this study
    jp.write_text("\n".join(lines) + "\n")
    out.unlink()  # the results file gone: the journal is the record
    rc, stdout, err = cli("explore", str(tmp_path / "s.toml"), "--out", str(out), "--scheduler", "serial", "--quiet")
    assert rc == 0, err
    warn = [ln for ln in err.splitlines() if "warning" in ln]
    assert len(warn) == 1 and "line 2: not JSON" in warn[0] and "(and 2 more lines)" in warn[0]
    assert "2 computed, 1 already done" in stdout  # points 0 and 1 again, point 2 kept
    ds = flapmech.explore.open_results(out)
    assert list(ds["status"].values) == ["ok"] * 3
    np.testing.assert_array_equal(ds["mean_lift_N"].values, ref["mean_lift_N"].values)


def test_journal_line_problems_are_numbered(tmp_path):
    from flapmech.explore.journal import MAGIC, Journal

    jp = tmp_path / "j"
    jp.write_text(json.dumps(dict(kind=MAGIC, spec_hash="h")) + "\n" + "[" * 100_000 + "]" * 100_000 + "\n"
                  + '[1, 2]\n{"id": "3"}\n{"id": 1, "status": "ok"}\n')
    j = Journal.open(jp, dict(kind=MAGIC, spec_hash="h"), changed_message=str)
    try:
        assert [n for n, _ in j.bad_lines] == [2, 3, 4] and list(j.records) == [1]
        assert "not JSON" in j.bad_lines[0][1] and "list" in j.bad_lines[1][1] and "'3'" in j.bad_lines[2][1]
    finally:
        j.close()


@pytest.mark.parametrize("command,text", [
    ("design", "a = " + "[" * 10_000 + "]" * 10_000 + "\n"),
    ("mission", "a = " + "{b = " * 5_000 + "1" + "}" * 5_000 + "\n"),
])
def test_pathologically_nested_toml_is_one_line(cli, tmp_path, command, text):
    path = tmp_path / "nested.toml"
    path.write_text(text)
    rc, out, err = cli(command, "show", str(path))
    assert_one_line_error(rc, err, "nested.toml", "too deeply")


@pytest.mark.parametrize("parameter,value,unit", [
    ("springs.K_f1_Nm_per_rad", "3 mm", "N*m/rad"),
    ("resistance_ohm", "3 V", "ohm"),
    ("gear_ratio", "3 mm", "dimensionless"),
])
def test_range_option_of_the_wrong_dimension_is_one_line(cli, parameter, value, unit):
    rc, out, err = cli("drivetrain-sweep", "--parameter", parameter, "--min", value)
    assert_one_line_error(rc, err, "--min", "wrong unit", unit)


def test_range_option_with_units_converts(cli):
    from flapmech.cli.drivetrain_sweep_cmd import _value_range
    from flapmech.actuator.motor import load_motor

    wing, motor = flapmech.default_design(), load_motor("kp00")
    base, lo, hi = _value_range(wing, motor, "springs.K_f1_Nm_per_rad", (None, None), ("20 mN*m/rad", "0.05"))
    assert (lo, hi) == (pytest.approx(0.02), 0.05) and base == wing.springs.K_f1_Nm_per_rad


def test_contradicting_mass_allowances_name_the_keys(cli, tmp_path):
    path = tmp_path / "m.toml"
    path.write_text('name = "m"\n[vehicle]\nwing_mass_allowance_kg = "3 g"\nwings_frame_linkage_mass_kg = "5 g"\n')
    rc, out, err = cli("mission", "validate", str(path))
    assert_one_line_error(rc, err, "wing_mass_allowance_kg", "wings_frame_linkage_mass_kg", "-1 g")
    # the allowance of every wing exactly the frame's share is still a vehicle (a weightless frame)
    path.write_text('name = "m"\n[vehicle]\nwing_mass_allowance_kg = "2.5 g"\nwings_frame_linkage_mass_kg = "5 g"\n')
    assert cli("mission", "validate", str(path))[0] == 0
