"""The throttle envelope: folds against a brute-force scan of cold starts, the hover throttle
against a direct solve, and one-line refusals of bad input."""

import json

import numpy as np
import pytest

from flapmech.cli import main
from flapmech.errors import InputError
from flapmech.solvers.drivetrain import Resonant, Rest, drivetrain_continuation, drivetrain_steady_state
from flapmech.solvers.drivetrain.envelope import ThrottleEnvelope, envelope
from flapmech.vehicle import default_vehicle, vehicle_at
from helpers import FLAT_CELL, FLAT_CELL_TOML, LIGHT_MISSION, SOFT_START, assert_one_line_error

WEIGHT_N = 0.15
SOCS = (1.0, 0.0)
MIN_THROTTLE = 0.5
#: The brute-force scan: throttle from MIN_THROTTLE to 1 in steps of 0.05 (a fold lies between two
#: of its points, or within FOLD_TOL of one).
SCAN = np.linspace(MIN_THROTTLE, 1.0, 11)
FOLD_TOL = 0.01


@pytest.fixture(scope="module")
def flat():
    return default_vehicle().replace(battery=FLAT_CELL, startup=SOFT_START)


@pytest.fixture(scope="module")
def env(flat):
    return envelope(flat, WEIGHT_N, states_of_charge=SOCS, min_throttle=MIN_THROTTLE)


def _cold_points(vehicle, soc, d):
    """The distinct operating points (crank speed, Hz) the cold starts from rest and from the
    resonant seed reach at throttle ``d`` (distinct: 2 % apart)."""
    found = []
    for start in (Rest(), Resonant()):
        st = drivetrain_steady_state(vehicle_at(vehicle, soc, d), start=start)
        if st.converged and all(abs(st.mean_crank_speed_hz - f) > 0.02 * f for f in found):
            found.append(st.mean_crank_speed_hz)
    return found


def _speeds_at(charge, d):
    """Crank speeds (Hz) where the envelope's curves cross throttle ``d`` (linear between points)."""
    out = []
    for b in charge.branches:
        t, f = b.throttle, b.mean_crank_speed_hz
        for i in range(t.size - 1):
            if (t[i] - d) * (t[i + 1] - d) <= 0.0 and t[i] != t[i + 1]:
                out.append(f[i] + (d - t[i]) / (t[i + 1] - t[i]) * (f[i + 1] - f[i]))
    return out


def assert_folds_match_cold_scan(vehicle, charge, scan):
    """Where the number of operating points the cold starts reach changes between two throttles of
    ``scan``, ``charge``'s continuation has a fold, and nowhere else; every point the scan reaches
    lies on a traced curve (to 1 %, linear between its points). Returns (changes, folds, counts)."""
    counts = []
    for d in scan:
        points = _cold_points(vehicle, charge.state_of_charge, d)
        counts.append(len(points))
        speeds = _speeds_at(charge, d)
        for f in points:
            assert speeds and min(abs(s - f) / f for s in speeds) < 0.01, (d, f, speeds)
    changes = [(scan[i], scan[i + 1]) for i in range(scan.size - 1) if counts[i] != counts[i + 1]]
    folds = [f.throttle for f in charge.folds]
    for f in folds:
        assert any(a - FOLD_TOL <= f <= b + FOLD_TOL for a, b in changes), (f, changes, counts)
    for a, b in changes:
        assert any(a - FOLD_TOL <= f <= b + FOLD_TOL for f in folds), ((a, b), folds, counts)
    return changes, folds, counts


@pytest.mark.parametrize("k", range(len(SOCS)))
def test_the_folds_match_a_brute_force_scan_of_cold_starts(flat, env, k):
    """Where the number of operating points the cold starts reach changes between two scan points,
    the continuation has a fold, and nowhere else; every point the scan reaches lies on a curve."""
    charge = env.states_of_charge[k]
    assert charge.converged, charge.message
    changes, folds, counts = assert_folds_match_cold_scan(flat, charge, SCAN)
    assert changes and folds, (counts, folds)


def test_the_fast_branch_ends_in_a_fold_where_the_lift_jumps(env):
    for charge in env.states_of_charge:
        (fold,) = charge.folds
        assert fold.turns == "down" and fold.kind == "jump" and fold.landing_lift_N > 2 * fold.total_lift_N


@pytest.mark.parametrize("k", range(len(SOCS)))
def test_the_hover_throttle_holds_the_weight_when_solved_there(flat, env, k):
    charge = env.states_of_charge[k]
    assert charge.start_reaches_hover_branch and 0.5 < charge.hover_throttle < 1.0, charge.message
    st = drivetrain_steady_state(vehicle_at(flat, charge.state_of_charge, charge.hover_throttle), start=Resonant())
    assert st.converged and st.stable
    assert st.total_lift_N == pytest.approx(WEIGHT_N, rel=1e-4)
    # the start-up's orbit (the throttle ramp's) sought from the resonant seed: the same to Newton's tolerance
    full = drivetrain_steady_state(vehicle_at(flat, charge.state_of_charge, 1.0), start=Resonant())
    assert charge.max_lift_to_weight == pytest.approx(full.total_lift_N / WEIGHT_N, rel=1e-6)


def test_the_envelope_is_a_result_with_json_per_state_of_charge(env):
    assert isinstance(env, ThrottleEnvelope) and env.converged and env.hovers_everywhere
    d = json.loads(json.dumps(env.to_dict(), allow_nan=False))
    assert [c["state_of_charge"] for c in d["states_of_charge"]] == list(SOCS)
    for c in d["states_of_charge"]:
        assert set(c) >= {"branches", "folds", "hover_throttle", "max_lift_to_weight", "start_reaches_hover_branch"}
        for b in c["branches"]:
            assert len(b["throttle"]) == len(b["total_lift_N"]) == len(b["stable"]) > 2
            assert min(b["throttle"]) >= MIN_THROTTLE and max(b["throttle"]) <= 1.0


@pytest.mark.parametrize("kwargs, key", [
    (dict(states_of_charge=()), "states_of_charge"),
    (dict(states_of_charge=(1.0, 1.2)), "states_of_charge"),
    (dict(states_of_charge=(-0.1,)), "states_of_charge"),
    (dict(min_throttle=0.0), "min_throttle"),
    (dict(min_throttle=1.5), "min_throttle"),
])
def test_bad_input_is_refused_with_one_line(flat, kwargs, key):
    with pytest.raises(InputError) as err:
        envelope(flat, WEIGHT_N, **kwargs)
    assert err.value.key == key and "\n" not in str(err.value)


def test_the_throttle_continuation_refuses_a_range_outside_0_1_and_parts(flat):
    with pytest.raises(InputError, match="value_range"):
        drivetrain_continuation(flat, parameter="throttle", value_range=(0.5, 1.2))
    with pytest.raises(InputError, match="vehicle"):
        drivetrain_continuation(flat.parts(), parameter="throttle", value_range=(0.5, 1.0))
    with pytest.raises(InputError, match="state_of_charge"):
        drivetrain_continuation(flat, parameter="throttle", value_range=(0.5, 1.0), state_of_charge=2.0)


@pytest.mark.parametrize("argv, needle", [
    (["--states-of-charge", ""], "--states-of-charge"),
    (["--states-of-charge", "1,1.5"], "--states-of-charge"),
    (["--throttle-min", "1.5"], "--throttle-min"),
    (["--throttle-min", "0"], "--throttle-min"),
])
def test_the_command_refuses_bad_options_with_one_line(cli, argv, needle):
    rc, _, err = cli("envelope", *argv)
    assert_one_line_error(rc, err, needle)


def test_envelope_cli_json(tmp_path, capsys):
    (tmp_path / "flat.toml").write_text(FLAT_CELL_TOML)
    (tmp_path / "light.toml").write_text(LIGHT_MISSION)
    assert main(["envelope", str(tmp_path / "flat.toml"), "--mission", str(tmp_path / "light.toml"),
                 "--states-of-charge", "1", "--throttle-min", "0.7", "--json", "--plot",
                 str(tmp_path / "e.png")]) == 0
    out = json.loads(capsys.readouterr().out)
    (c,) = out["states_of_charge"]
    assert out["weight_N"] > 0 and c["state_of_charge"] == 1.0 and (tmp_path / "e.png").stat().st_size > 0
    assert c["start_reaches_hover_branch"] == (c["hover_throttle"] is not None)
    assert c["max_lift_to_weight"] == pytest.approx(c["start_total_lift_N"] / out["weight_N"])
