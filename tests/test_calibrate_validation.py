"""The validation case (flapmech/data/validation/): the published measurements as read, the
source's pitch relation at its limits, and the mechanism's design converted to SI consistently
(its linear resonance falls inside the measured band)."""

import math

import numpy as np
import pytest

from flapmech.calibrate.validation import case_design, case_sweeps, pitch_from_spar_projection_deg
from flapmech.dynamics.model import Oscillator


def test_the_sweeps_hold_the_published_rows():
    sweeps = case_sweeps()
    assert sorted(sweeps) == [120.0, 150.0, 180.0, 190.0, 200.0]
    counts = {v: d.frequency_hz.size for v, d in sweeps.items()}
    assert counts == {120.0: 9, 150.0: 10, 180.0: 9, 190.0: 8, 200.0: 8}  # 44 rows in the file
    pitch = {v: int(np.isfinite(d.values["rotation_max_deg"]).sum()) for v, d in sweeps.items()
             if "rotation_max_deg" in d.values}
    assert pitch == {150.0: 3, 180.0: 3, 200.0: 2}  # the rows whose spars were recorded
    top = sweeps[200.0]
    i = int(np.argmax(top.values["flap_amplitude_pp_deg"]))
    assert (top.frequency_hz[i], top.values["flap_amplitude_pp_deg"][i]) == (150.0, 92.26)
    assert not any(any(d.std_given.values()) for d in sweeps.values())  # none published


def test_the_pitch_relation_at_its_limits():
    assert pitch_from_spar_projection_deg(0.0) == pytest.approx(0.0, abs=1e-6)  # spar seen flat: no pitch
    assert pitch_from_spar_projection_deg(45.0) == pytest.approx(90.0)  # seen at the view angle: on edge
    a = [pitch_from_spar_projection_deg(x) for x in np.linspace(1, 44, 20)]
    assert np.all(np.diff(a) > 0)


def test_the_mechanism_resonates_inside_the_measured_band():
    d = case_design()
    assert d.drive.kind == "force_actuator"
    f_flap, f_pitch = sorted(Oscillator.from_design(d).linear_natural_frequencies_hz())
    # the measured stroke peaks at 150-165 Hz: a unit slip (mN mm, mg mm^2) would put it decades away
    assert 100 < f_flap < 210
    assert f_pitch > f_flap
    assert math.isclose(d.wing.span_m * d.wing.chord_m, 54.4e-6, rel_tol=1e-9)
