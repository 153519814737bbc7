"""The throttle envelope of the vehicle the default mission co-designs on its cell
(tests/data/codesigned-battery-vehicle.toml, what `flapmech optimize --drive coupled` writes): its
folds against a brute-force scan of cold starts at full charge and at cutoff, its start-up on the
branch that hovers, and its hover throttle against a direct solve."""

from pathlib import Path

import numpy as np
import pytest

from flapmech.cli.vehicle_cmd import built_weight_N
from flapmech.solvers.drivetrain import Rest, drivetrain_steady_state
from flapmech.solvers.drivetrain.envelope import envelope
from flapmech.vehicle import load_vehicle, vehicle_at
from test_envelope import assert_folds_match_cold_scan

VEHICLE = Path(__file__).parent / "data" / "codesigned-battery-vehicle.toml"
SOCS = (1.0, 0.0)  # full charge, and the empty cell (the cutoff of this cell at these currents)
MIN_THROTTLE = 0.5
SCAN = np.linspace(MIN_THROTTLE, 1.0, 11)


@pytest.fixture(scope="module")
def vehicle():
    return load_vehicle(VEHICLE)


@pytest.fixture(scope="module")
def weight(vehicle):
    return built_weight_N(vehicle, drivetrain_steady_state(vehicle_at(vehicle, 1.0, 1.0), start=Rest()))


@pytest.fixture(scope="module")
def env(vehicle, weight):
    return envelope(vehicle, weight, states_of_charge=SOCS, min_throttle=MIN_THROTTLE)


@pytest.mark.parametrize("k", range(len(SOCS)))
def test_the_folds_match_a_brute_force_scan_of_cold_starts(vehicle, env, k):
    """The number of distinct operating points the cold starts (from rest, from the resonant seed)
    reach changes between two scan points exactly where the continuation has a fold, and every
    point they reach lies on a traced curve."""
    charge = env.states_of_charge[k]
    assert charge.converged, charge.message
    assert_folds_match_cold_scan(vehicle, charge, SCAN)


@pytest.mark.parametrize("k", range(len(SOCS)))
def test_switched_on_it_reaches_the_branch_that_hovers(vehicle, env, weight, k):
    """From rest at full throttle it lifts more than its weight at full charge and on an empty cell,
    and the hover throttle solved directly (warm from that start-up) holds the weight."""
    from flapmech.solvers.drivetrain import Warm

    charge = env.states_of_charge[k]
    assert charge.start_reaches_hover_branch and charge.max_lift_to_weight > 1.0, charge.message
    assert MIN_THROTTLE < charge.hover_throttle < 1.0
    full = drivetrain_steady_state(vehicle_at(vehicle, charge.state_of_charge, 1.0), start=Rest())
    assert full.converged and full.stable and full.total_lift_N > weight
    st = drivetrain_steady_state(vehicle_at(vehicle, charge.state_of_charge, charge.hover_throttle), start=Warm(full))
    assert st.converged and st.total_lift_N == pytest.approx(weight, rel=1e-3)
