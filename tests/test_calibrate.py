"""Calibration to measurements (flapmech/calibrate/): synthetic round trips recover the design that
made the data within the reported intervals, a pair the model sees only as a product is reported
as not identifiable, the written design reproduces the fitted predictions, and the command never
overwrites its input."""

from __future__ import annotations

import json

import numpy as np
import pytest

import flapmech
from flapmech.calibrate import calibrate, measurements_from_table, with_values

KEYS = ("springs.K_f1_Nm_per_rad", "wing.holder_inertia_kg_m2")
NOISE_DEG = 0.5


@pytest.fixture(scope="module")
def base():
    """The default wing on 6 blade elements (fast; the fit does not depend on the resolution)."""
    return flapmech.default_design().replace(aero=dict(n_strips=6))


def synthetic(design, freqs, noise_deg, rng, quantities=("flap_amplitude_deg", "rotation_max_deg")):
    """Measurements made by flapmech's own steady states of ``design``, plus Gaussian noise."""
    ss = [flapmech.steady_state(design, f) for f in freqs]
    assert all(s.converged for s in ss)
    exact = {"flap_amplitude_deg": [s.flap_amplitude_deg for s in ss],
             "rotation_max_deg": [s.max_rotation_deg for s in ss]}
    values = {q: np.asarray(exact[q]) + rng.normal(0.0, noise_deg, len(freqs)) for q in quantities}
    return measurements_from_table(freqs, values, {q: np.full(len(freqs), noise_deg) for q in quantities})


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_round_trip_recovers_the_design_within_its_intervals(base, seed):
    rng = np.random.default_rng(seed)
    factors = 1.0 + rng.uniform(-0.15, 0.15, 2)
    start = np.array([base.springs.K_f1_Nm_per_rad, base.wing.holder_inertia_kg_m2])
    true = start * factors
    data = synthetic(with_values(base, KEYS, true), np.linspace(8.0, 10.5, 7), NOISE_DEG, rng)
    cal = calibrate(base, data, KEYS)
    assert cal.converged, cal.message
    assert cal.identifiable.all(), cal.message
    assert np.all((cal.ci95_low <= true) & (true <= cal.ci95_high)), (cal.ci95_low, true, cal.ci95_high)
    # the fit explains the data down to the noise, from residuals many times larger
    for q, rms in cal.residual_rms.items():
        assert rms < 2.5 * NOISE_DEG < cal.residual_rms_start[q], (q, rms, cal.residual_rms_start[q])
    assert 0.2 < cal.reduced_chi_square < 3.0
    assert np.all(np.abs(cal.value - true) < np.abs(start - true) + 3 * cal.std)
    assert cal.points_used == 7 and cal.values_used == 14


def test_stated_uncertainties_the_residuals_exceed_are_scaled_up_never_down(base):
    # noise three times what the file states: the intervals widen by the residuals (Birge's ratio)
    rng = np.random.default_rng(7)
    start = np.array([base.springs.K_f1_Nm_per_rad, base.wing.holder_inertia_kg_m2])
    true = start * [1.06, 0.95]
    freqs = np.linspace(8.0, 10.5, 7)
    noisy = synthetic(with_values(base, KEYS, true), freqs, 3 * NOISE_DEG, rng)
    understated = measurements_from_table(freqs, noisy.values, {q: np.full(freqs.size, NOISE_DEG)
                                                                for q in noisy.values})
    cal = calibrate(base, understated, KEYS)
    assert cal.converged and cal.identifiable.all(), cal.message
    assert cal.reduced_chi_square > 2.0
    assert cal.std_scaled_by_residuals
    # an independent covariance: the same fit with the uncertainties stated at the size the
    # residuals show (every std times Birge's ratio) gives the same standard errors
    ratio = 1.01 * np.sqrt(cal.reduced_chi_square)  # just above: chi^2 / (m - n) ends just below 1
    restated = measurements_from_table(freqs, noisy.values, {q: np.full(freqs.size, NOISE_DEG * ratio)
                                                             for q in noisy.values})
    again = calibrate(base, restated, KEYS)
    assert np.allclose(again.value, cal.value, rtol=2e-3)
    assert np.allclose(again.std, cal.std, rtol=0.1)
    assert not again.std_scaled_by_residuals
    # below 1 the stated uncertainties are kept: the same data stated with their true size
    honest = measurements_from_table(freqs, noisy.values, {q: np.full(freqs.size, 10 * NOISE_DEG)
                                                           for q in noisy.values})
    wide = calibrate(base, honest, KEYS)
    assert wide.reduced_chi_square < 1 and not wide.std_scaled_by_residuals


def test_the_calibrated_file_reproduces_the_fitted_predictions(base, tmp_path):
    """The design written by the command, loaded back and solved afresh, gives what the fit predicted."""
    rng = np.random.default_rng(5)
    freqs = np.array([8.4, 9.0, 9.6, 10.2])
    data = synthetic(with_values(base, KEYS[:1], [base.springs.K_f1_Nm_per_rad * 1.1]), freqs, NOISE_DEG, rng)
    design_file = tmp_path / "wing.toml"
    base.save(design_file)
    csv = tmp_path / "measured.csv"
    rows = ["frequency_hz,flap_amplitude_deg,flap_amplitude_deg_std,rotation_max_deg"]
    rows += [f"{f:g},{a:.6f},{NOISE_DEG},{r:.6f}" for f, a, r in
             zip(freqs, data.values["flap_amplitude_deg"], data.values["rotation_max_deg"])]
    csv.write_text("\n".join(rows) + "\n")
    out, fig = tmp_path / "calibrated.toml", tmp_path / "fit.png"
    rc, stdout, err = _run(["calibrate", str(design_file), str(csv), "--fit", KEYS[0], "--out", str(out), "--json",
                            "--plot", str(fig)])
    assert rc == 0, err
    d = json.loads(stdout)
    for k in ("converged", "message", "parameters", "correlation", "residual_rms", "points_used", "design_file"):
        assert k in d
    assert d["converged"] and d["design_file"] == str(out) and d["points_used"] == 4
    p = d["parameters"][KEYS[0]]
    assert set(p) >= {"value", "std", "ci95_low", "ci95_high", "identifiable"}
    assert p["ci95_low"] < p["value"] < p["ci95_high"] and p["identifiable"]
    assert d["correlation"] == [[1.0]]
    # rotation_max_deg had no std column: the default relative uncertainty, the covariance scaled
    assert d["std_scaled_by_residuals"] is True
    written = flapmech.load_design(out)
    assert written.springs.K_f1_Nm_per_rad == pytest.approx(p["value"], rel=1e-5)
    assert written.wing == base.wing and written.aero == base.aero
    again = [flapmech.steady_state(written, f).flap_amplitude_deg for f in freqs]
    assert np.allclose(again, d["points"]["predicted"]["flap_amplitude_deg"], atol=1e-3)
    assert fig.stat().st_size > 10_000


def _run(argv):
    import contextlib
    import io

    from flapmech.cli import main

    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        rc = main(argv)
    return rc, out.getvalue(), err.getvalue()


def test_a_pair_that_enters_only_as_a_product_is_not_identifiable(base):
    """With the inertias given directly, the wing's mass and its centre-of-mass offset enter the
    model only through the gravity moment m g z_w: the data fix m z_w, not m and z_w."""
    from flapmech.wing.geometry import mass_properties

    mp = mass_properties(base.wing)
    wing = dict(mass_model="inertia", wing_mass_kg=2e-3, com_chord_offset_m=0.03, Jx_kg_m2=mp.Jx_kg_m2,
                Jy_kg_m2=mp.Jy_kg_m2, Jz_kg_m2=mp.Jz_kg_m2, Jyz_kg_m2=mp.Jyz_kg_m2)
    d = base.replace(wing=wing, springs=dict(K_r1_Nm_per_rad=3e-3))
    pair = ("wing.wing_mass_kg", "wing.com_chord_offset_m")
    data = synthetic(with_values(d, pair, [2.4e-3, 0.03]), np.linspace(7.5, 9.0, 5), 0.05,
                     np.random.default_rng(3))
    cal = calibrate(d, data, pair)
    assert not cal.identifiable.any(), cal.message
    assert abs(cal.correlation[0, 1]) > 0.99
    assert np.isnan(cal.std).all() and np.isnan(cal.ci95_low).all()
    assert "combination" in cal.message and "not each one" in cal.message
    # what the data do fix, the product, is recovered
    assert cal.value[0] * cal.value[1] == pytest.approx(2.4e-3 * 0.03, rel=0.02)
    # the same data fix one of the two when the other is held
    one = calibrate(d, data, pair[:1])
    assert one.identifiable.all() and one.ci95_low[0] < 2.4e-3 < one.ci95_high[0], one.message


GOOD_HEADER = "frequency_hz,flap_amplitude_deg,flap_amplitude_deg_std"


@pytest.mark.parametrize("text, needles", [
    ("", ("is empty",)),
    ("# only a comment\n", ("is empty",)),
    (GOOD_HEADER + "\n", ("no data rows",)),
    ("frequency_hz,flap_amplitude_degs\n9,50\n", ("row 1, column flap_amplitude_degs", "unknown column")),
    (GOOD_HEADER + "\n9,50,0.5\n9.5,abc,0.5\n", ("row 3, column flap_amplitude_deg", "'abc' is not a number")),
    (GOOD_HEADER + "\n9,50,0.5\n9.5,52,-0.5\n", ("row 3, column flap_amplitude_deg_std", "> 0")),
    (GOOD_HEADER + "\n9,50,0.5\n,52,0.5\n", ("row 3, column frequency_hz", "missing frequency")),
    (GOOD_HEADER + "\n9,50,0.5\n# a note\n9,52,0.5\n", ("row 4, column frequency_hz", "duplicate frequency 9 Hz",
                                                         "also row 2")),
    ("flap_amplitude_deg\n50\n", ("row 1", "no frequency_hz column")),
    (GOOD_HEADER + "\n9,50,\n", ("row 2, column flap_amplitude_deg_std", "missing")),
    (GOOD_HEADER + "\n9,50,0.5,7\n", ("row 2", "4 cells for 3 columns")),
    ("t_s,theta_deg\n0,1\n0.1,2\n", ("psi_deg",)),
])
def test_a_bad_measurement_file_is_one_line_naming_file_row_and_column(tmp_path, text, needles):
    csv = tmp_path / "bad.csv"
    csv.write_text(text)
    rc, out, err = _run(["calibrate", str(_design(tmp_path)), str(csv), "--fit", KEYS[0], "--out",
                         str(tmp_path / "o.toml")])
    assert rc == 2, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("flapmech: error:"), err
    assert str(csv) in lines[0]
    for n in needles:
        assert n in lines[0], lines[0]
    assert not (tmp_path / "o.toml").exists()


def _design(tmp_path):
    p = tmp_path / "wing.toml"
    if not p.exists():
        flapmech.default_design().save(p)
    return p


def test_bad_fit_keys_are_refused(tmp_path):
    csv = tmp_path / "m.csv"
    csv.write_text(GOOD_HEADER + "\n9,50,0.5\n")
    for keys, needle in (("springs.K_f1", "unknown key"), ("aero.n_strips", "not a continuous number"),
                         ("wing.planform", "not a continuous number"),
                         (f"{KEYS[0]},{KEYS[0]}", "given twice"), (f"{KEYS[0]},{KEYS[1]}", "cannot fix 2")):
        rc, out, err = _run(["calibrate", str(_design(tmp_path)), str(csv), "--fit", keys,
                             "--out", str(tmp_path / "o.toml")])
        assert rc == 2 and len(err.strip().splitlines()) == 1 and needle in err, err


def test_a_calibration_never_overwrites_its_input(tmp_path, monkeypatch):
    design_file = _design(tmp_path)
    csv = tmp_path / "m.csv"
    csv.write_text(GOOD_HEADER + "\n9,50,0.5\n9.5,55,0.5\n")
    before = design_file.read_bytes(), csv.read_bytes()
    monkeypatch.chdir(tmp_path)
    (tmp_path / "link.toml").symlink_to(design_file)
    (tmp_path / "sub").mkdir()
    for out in (str(design_file), "wing.toml", "./sub/../wing.toml", "link.toml"):
        rc, _, err = _run(["calibrate", str(design_file), str(csv), "--fit", KEYS[0], "--out", out])
        assert rc == 2 and "never overwrites its input" in err and len(err.strip().splitlines()) == 1, err
    rc, _, err = _run(["calibrate", str(design_file), str(csv), "--fit", KEYS[0], "--out", str(csv)])
    assert rc == 2 and len(err.strip().splitlines()) == 1, err
    assert (design_file.read_bytes(), csv.read_bytes()) == before


def test_a_time_series_reduces_to_its_operating_point(base, tmp_path):
    """Two periods of a steady state written as tracked samples read back as its frequency, its
    amplitude, its rotation and its mean lift; the residual of the reduction is the sampling's."""
    from flapmech.calibrate import load_measurements

    f = 9.2
    ss = flapmech.steady_state(base, f)
    n = ss.t.size - 1
    t = np.concatenate([ss.t[:-1], ss.t[:-1] + 1.0 / f, [ss.t[-1] + 1.0 / f]]) + 0.013
    cols = [np.concatenate([v[:-1], v[:-1], v[-1:]]) for v in (ss.theta_rad, ss.psi_rad, ss.lift_N)]
    csv = tmp_path / "video.csv"
    rows = ["# tracked at 256 frames per period", "t_s,theta_deg,psi_deg,lift_N"]
    rows += [f"{t[i]:.9f},{np.degrees(cols[0][i]):.6f},{np.degrees(cols[1][i]):.6f},{cols[2][i]:.9f}"
             for i in range(2 * n + 1)]
    csv.write_text("\n".join(rows) + "\n")
    m = load_measurements(csv)
    assert m.form == "time_series" and m.frequency_hz == pytest.approx([f], rel=1e-6)
    assert m.values["flap_amplitude_pp_deg"][0] == pytest.approx(2 * ss.flap_amplitude_deg, rel=1e-3)
    assert m.values["rotation_max_deg"][0] == pytest.approx(ss.max_rotation_deg, rel=1e-3)
    assert m.values["mean_lift_N"][0] == pytest.approx(ss.mean_lift_N, rel=1e-3)
    assert not any(m.std_given.values())  # one period's scatter is no uncertainty: the default is taken


def test_a_sine_wave_reduces_to_its_frequency_and_amplitude():
    from flapmech.calibrate import reduce_time_series

    t = np.arange(0, 4.7 / 8.5, 1 / 2000)
    rng = np.random.default_rng(0)
    theta = 35 * np.sin(2 * np.pi * 8.5 * t + 0.4) + 2.0 + rng.normal(0, 0.05, t.size)
    psi = 55 * np.sin(2 * np.pi * 8.5 * t - 1.0)
    r = reduce_time_series(t, theta, psi)
    assert r["frequency_hz"][0] == pytest.approx(8.5, rel=1e-3)
    assert r["flap_amplitude_pp_deg"][0] == pytest.approx(70.0, abs=0.3)
    assert r["rotation_max_deg"][0] == pytest.approx(55.0, abs=0.1)
    assert r["flap_amplitude_pp_deg"][1] is not None and r["flap_amplitude_pp_deg"][1] < 0.3


def test_a_vehicle_keeps_its_drive_train(tmp_path):
    """A vehicle file is calibrated in its wing keys and written back as a vehicle, its drive train as it was."""
    from flapmech.vehicle import default_vehicle, load_vehicle

    v = default_vehicle().replace(aero=dict(n_strips=6))
    src = tmp_path / "vehicle.toml"
    v.save(src)
    freqs = np.array([8.6, 9.2, 9.8])
    amp = [flapmech.steady_state(with_values(v.design, KEYS[:1], [0.04]), f).flap_amplitude_deg for f in freqs]
    csv = tmp_path / "m.csv"
    csv.write_text("frequency_hz,flap_amplitude_deg,flap_amplitude_deg_std\n"
                   + "".join(f"{f:g},{a:.6f},0.2\n" for f, a in zip(freqs, amp)))
    out = tmp_path / "calibrated.toml"
    rc, stdout, err = _run(["calibrate", str(src), str(csv), "--fit", KEYS[0], "--out", str(out), "--json"])
    assert rc == 0, err
    p = json.loads(stdout)["parameters"][KEYS[0]]
    assert p["value"] == pytest.approx(0.04, rel=1e-4)  # noise-free data: the truth itself
    cal = load_vehicle(out)
    assert cal.springs.K_f1_Nm_per_rad == pytest.approx(p["value"], rel=1e-6)
    assert (cal.motor, cal.linkage, cal.supply, cal.battery) == (v.motor, v.linkage, v.supply, v.battery)
