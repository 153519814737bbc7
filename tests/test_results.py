"""One result interface: every result says whether it converged (or is feasible) and why, exports
JSON-safe dicts, draws on the axes it is given without pyplot's global state, and prints short.

The results are small but real: a 3-cycle simulation, one steady state, a 5-point frequency
response, the kp00 curves, a 1-start linkage synthesis, a 2-point serial study and the
optimizer's result for the default mission (cached per process, shared with the report tests).
"""

import json
import math

import numpy as np
import pytest

import flapmech
import flapmech.optimize


@pytest.fixture(scope="module")
def results(tmp_path_factory):
    from flapmech.actuator.linkage import synthesize_double_fourbar
    from flapmech.actuator.motor import load_motor
    from flapmech.explore import load_study, run_study

    d = flapmech.default_design()
    spec = tmp_path_factory.mktemp("study") / "s.toml"
    spec.write_text('[fixed]\n"aero.n_strips" = 6\n[parameters]\n"wing.span_m" = {values = ["150 mm", "160 mm"]}\n'
                    '"wing.chord_m" = {values = ["60 mm", "64 mm"]}\n')
    return {
        "Simulation": flapmech.simulate(d, cycles=3),
        "SteadyState": flapmech.steady_state(d),
        "FrequencyResponse": flapmech.frequency_response(d, np.linspace(8.5, 10.0, 5)),
        "MotorCurves": load_motor("kp00").curves(num=41),
        "DoubleFourBar": synthesize_double_fourbar(30.0, n_starts=1),
        "StudyRun": run_study(load_study(spec), scheduler="serial"),
        "OptimizationResult": flapmech.optimize.paper_results()["peak-power"],
        "DriveTrainSteadyState": flapmech.drivetrain_steady_state(),
    }


NAMES = ["Simulation", "SteadyState", "FrequencyResponse", "MotorCurves", "DoubleFourBar", "StudyRun",
         "OptimizationResult", "DriveTrainSteadyState"]


@pytest.mark.parametrize("name", NAMES)
def test_status_and_message(results, name):
    r = results[name]
    ok = r.feasible if hasattr(r, "feasible") else r.converged
    assert isinstance(ok, bool) and ok, f"{name}: {r.message}"
    assert isinstance(r.message, str) and r.message


@pytest.mark.parametrize("name", NAMES)
def test_to_dict_is_json_safe(results, name):
    d = results[name].to_dict()
    text = json.dumps(d, allow_nan=False)  # raises on NaN/inf or a numpy type
    assert json.loads(text) == d


def test_nan_becomes_null():
    from flapmech.results import jsonable

    assert jsonable({"a": float("nan"), "b": np.float64(np.inf), "c": np.array([1.0, np.nan]),
                     "d": (np.int64(2), np.bool_(True))}) == {"a": None, "b": None, "c": [1.0, None], "d": [2, True]}


@pytest.mark.parametrize("name", NAMES)
def test_repr_is_short_and_says_the_status(results, name):
    text = repr(results[name])
    lines = text.splitlines()
    assert 2 <= len(lines) <= 6, text
    assert ("converged=" in lines[-1]) or ("feasible=" in lines[-1]), text
    assert max(len(line) for line in lines) < 160, text


@pytest.mark.parametrize("name", NAMES)
def test_plot_without_pyplot_and_on_given_axes(results, name):
    """A new Figure by default, outside pyplot's figure manager; the axes given are drawn on."""
    import matplotlib.pyplot as plt
    from matplotlib.figure import Figure

    r = results[name]
    args = ("wing.span_m", "wing.chord_m") if name == "StudyRun" else ()
    before = plt.get_fignums()
    fig = r.plot(*args)
    assert isinstance(fig, Figure)
    assert plt.get_fignums() == before  # pyplot's global state untouched
    drawn = sum(len(a.get_lines()) + len(a.collections) for a in fig.axes)
    assert drawn > 0
    target = Figure()
    n = len(fig.axes) - (1 if name in ("MotorCurves", "DoubleFourBar") else 0)  # twins are made inside
    axes = [target.add_subplot(n, 1, i + 1) for i in range(max(n, 1))]
    given = axes if len(axes) > 1 else axes[0]
    out = r.plot(*args, ax=given) if args else r.plot(given)
    assert out is target
    assert sum(len(a.get_lines()) for a in target.axes) > 0


@pytest.mark.parametrize("name", ["Simulation", "SteadyState", "FrequencyResponse", "MotorCurves", "StudyRun",
                                  "DriveTrainSteadyState"])
def test_to_xarray_where_there_is_an_axis(results, name):
    ds = results[name].to_xarray()
    assert ds.sizes and all(size > 0 for size in ds.sizes.values())


def test_the_loss_power_has_one_name(results):
    """Input = air + losses, where the losses include the lock's capture impulses (one name)."""
    for name in ("Simulation", "SteadyState"):
        r = results[name]
        assert not hasattr(r, "mean_friction_power_W")
    ss = results["SteadyState"]
    assert ss.mean_input_power_W == pytest.approx(ss.mean_aero_power_W + ss.mean_loss_power_W, rel=1e-6)


def test_method_is_a_strategy_object():
    with pytest.raises(flapmech.InputError, match="strategy object"):
        flapmech.optimize.optimize(method="simultaneous")
    assert isinstance(flapmech.optimize.method_named("iterative"), flapmech.optimize.Iterative)
    with pytest.raises(flapmech.InputError, match="not allowed"):
        flapmech.optimize.method_named("newton")


def test_motor_steady_state_does_not_clash():
    from flapmech.actuator import motor

    assert not hasattr(motor, "SteadyState")
    s = motor.load_motor("kp00").steady_state(2 * math.pi * 9.2)
    assert isinstance(s, motor.MotorSteadyState) and s is not flapmech.SteadyState


@pytest.mark.parametrize("argv, make", [
    (["steady", "--json"], lambda d: flapmech.steady_state(d)),
    (["simulate", "--cycles", "3", "--json"], lambda d: flapmech.simulate(d, cycles=3)),
    (["sweep", "--freq-min", "8.5", "--freq-max", "10", "--points", "5", "--json"],
     lambda d: flapmech.frequency_response(d, np.linspace(8.5, 10.0, 5))),
])
def test_json_output_is_to_dict(capsys, argv, make):
    from flapmech.cli import main

    assert main(argv) == 0
    printed = json.loads(capsys.readouterr().out)
    assert printed == make(flapmech.default_design()).to_dict()
