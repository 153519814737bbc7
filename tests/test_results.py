"""The result protocol (flapmech/results.py), checked on every public result class: each is frozen,
says whether it converged (or is feasible) and why, exports a JSON-safe dict, draws its main panel
on one Axes and every panel on a sequence of them without pyplot's global state, and prints short.

Every class on :class:`flapmech.results.Result`, and every class of the package that draws itself,
has a small real instance in :data:`FACTORIES`: a 3-cycle simulation, one steady state, a 5-point
frequency response, the kp00 curves, a 1-start linkage synthesis, a 2x2 serial study, the coupled
drive train's steady state (and what is built on it), and the optimizer's and the co-design's
results of short searches of the default mission (one start; three SLSQP iterations, 16
candidates): the protocol asks for a real result, not the optimum, and the optima themselves
(about a minute on one core) are checked by the optimizer's, co-design's and report's tests.
"""

import dataclasses
import importlib
import inspect
import json
import pkgutil

import numpy as np
import pytest

import flapmech
import flapmech.optimize
from flapmech.results import RESULT_CLASSES, Result
from helpers import FLAT_CELL, SOFT_START

_T, _RD = "translation", "rotational_damping"


def _study(tmp):
    from flapmech.explore import load_study, run_study

    spec = tmp / "s.toml"
    spec.write_text('[fixed]\n"aero.n_strips" = 6\n[parameters]\n"wing.span_m" = {values = ["150 mm", "160 mm"]}\n'
                    '"wing.chord_m" = {values = ["60 mm", "64 mm"]}\n')
    return run_study(load_study(spec), scheduler="serial")


def _aero_loads(get):
    from flapmech.aerodynamics.loads import aerodynamic_loads

    ss = get("SteadyState")
    return aerodynamic_loads(flapmech.default_design(), ss.t, ss.theta_rad, ss.psi_rad, ss.theta_dot_rad_s,
                             ss.psi_dot_rad_s)


def _comparison(get):
    from flapmech.report.codesign import compare_ideal_and_codesigned, vehicle_for_design
    from flapmech.vehicle import default_vehicle

    return compare_ideal_and_codesigned(vehicle_for_design(flapmech.default_design()), default_vehicle())


def _calibration():
    from flapmech.calibrate import calibrate, measurements_from_table, with_values

    base = flapmech.default_design().replace(aero=dict(n_strips=6))
    key = ("springs.K_f1_Nm_per_rad",)
    made = with_values(base, key, [base.springs.K_f1_Nm_per_rad * 1.05])
    f = np.array([8.6, 9.2, 9.8])
    amp = [flapmech.steady_state(made, x).flap_amplitude_deg + e for x, e in zip(f, (0.3, -0.2, 0.1))]
    return calibrate(base, measurements_from_table(f, {"flap_amplitude_deg": amp}), key)


def _import(path):
    module, name = path.rsplit(".", 1)
    return getattr(importlib.import_module(module), name)


#: Class name -> a real instance, from ``get`` (the other instances, by class name) and a temp folder.
FACTORIES = {
    "Simulation": lambda get, tmp: flapmech.simulate(flapmech.default_design(), cycles=3),
    "SteadyState": lambda get, tmp: flapmech.steady_state(flapmech.default_design()),
    "FrequencyResponse": lambda get, tmp: flapmech.frequency_response(flapmech.default_design(),
                                                                      np.linspace(8.5, 10.0, 5)),
    "AeroLoads": lambda get, tmp: _aero_loads(get),
    "SectionalPolar": lambda get, tmp: _import("flapmech.aerodynamics.sectional.sectional_polar")(),
    "AeroSensitivity": lambda get, tmp: _import("flapmech.explore.sensitivity.aero_sensitivity")(
        flapmech.default_design(), cases=(("paper", (_T,)), ("dickinson1999", (_T, _RD)))),
    "MotorCurves": lambda get, tmp: _import("flapmech.actuator.motor.load_motor")("kp00").curves(num=41),
    "DoubleFourBar": lambda get, tmp: _import("flapmech.actuator.linkage.synthesize_double_fourbar")(30.0,
                                                                                                     n_starts=1),
    "StudyRun": lambda get, tmp: _study(tmp),
    "OptimizationResult": lambda get, tmp: flapmech.optimize.optimize(
        flapmech.optimize.default_mission(), "peak-power", method=flapmech.optimize.Simultaneous(starts=1, max_iter=3)),
    "CoDesignResult": lambda get, tmp: flapmech.optimize.codesign(flapmech.optimize.default_mission().replace(
        actuator=dict(drive="coupled"), codesign=dict(power_source="supply", starts=1, max_evaluations=16))),
    "CodesignComparison": lambda get, tmp: _comparison(get),
    "DriveTrainSteadyState": lambda get, tmp: flapmech.drivetrain_steady_state(),
    "DriveTrainSweep": lambda get, tmp: _import("flapmech.solvers.drivetrain.drivetrain_continuation")(
        value_range=(3.3, 3.4), start="resonant"),
    "FlywheelSizing": lambda get, tmp: _import("flapmech.solvers.drivetrain.size_flywheel")(
        ripple_target=0.5 * get("DriveTrainSteadyState").speed_ripple),
    "IdealDriveComparison": lambda get, tmp: _import("flapmech.solvers.drivetrain.compare_with_ideal_drive")(
        result=get("DriveTrainSteadyState")),
    "LinkageLoads": lambda get, tmp: _import("flapmech.build.loads.linkage_loads")(get("DriveTrainSteadyState")),
    "BuildPackage": lambda get, tmp: _import("flapmech.build.package.build_vehicle")(
        steady=get("DriveTrainSteadyState")),
    "HoverFlight": lambda get, tmp: _import("flapmech.solvers.drivetrain.flight.hover_flight")(
        _import("flapmech.vehicle.default_vehicle")().replace(battery=dict(internal_resistance_ohm=0.02, cutoff_voltage_V=3.25,
                                                        ocv_table=((0.0, 3.3), (1.0, 3.45))), startup=SOFT_START),
        0.15, samples=10),
    "ThrottleEnvelope": lambda get, tmp: _import("flapmech.solvers.drivetrain.envelope.envelope")(
        _import("flapmech.vehicle.default_vehicle")().replace(battery=FLAT_CELL, startup=SOFT_START), 0.15,
        states_of_charge=(1.0,),
        min_throttle=0.7),
    "Calibration": lambda get, tmp: _calibration(),
    "ToleranceStudy": lambda get, tmp: _import("flapmech.explore.tolerance.tolerance_study")(
        samples=3, soc=None, scheduler="serial"),
}

#: The classes that have an axis to export along (time, frequency, crank speed, alpha, points, cases).
WITH_AXIS = {"Simulation", "SteadyState", "FrequencyResponse", "AeroLoads", "SectionalPolar", "AeroSensitivity",
             "MotorCurves", "StudyRun", "DriveTrainSteadyState", "DriveTrainSweep", "LinkageLoads", "HoverFlight",
             "ThrottleEnvelope", "Calibration", "ToleranceStudy"}

#: What a result class does not yet offer: (class, check) -> why (an xfail).
GAPS: dict = {}


def _result_classes() -> dict:
    """Every class on the base and every class that draws itself, walking the package: {name: class}."""
    found = {}
    for info in pkgutil.walk_packages(flapmech.__path__, "flapmech."):
        module = importlib.import_module(info.name)
        for name, obj in vars(module).items():
            if (inspect.isclass(obj) and obj.__module__ == module.__name__ and obj is not Result
                    and not name.startswith("_") and (issubclass(obj, Result) or callable(getattr(obj, "plot", None)))):
                found[name] = obj
    return found


CLASSES = _result_classes()


def _names(check, names=None):
    """``names`` (default every result class) as parameters, those with a gap in ``check`` xfailed."""
    return [pytest.param(n, marks=pytest.mark.xfail(reason=GAPS[n, check])) if (n, check) in GAPS else n
            for n in sorted(CLASSES if names is None else set(names) & set(CLASSES))]


@pytest.fixture(scope="module")
def results(tmp_path_factory):
    cache = {}

    def get(name):
        if name not in cache:
            cache[name] = FACTORIES[name](get, tmp_path_factory.mktemp(name))
        return cache[name]

    return get


def _status(r):
    return getattr(r, getattr(type(r), "status_name", "feasible" if hasattr(r, "feasible") else "converged"))


def _panels(fig) -> int:
    """The panels of a figure: its visible grid cells (twins share their panel's; colorbars have none)."""
    specs = {(a.get_subplotspec().rowspan, a.get_subplotspec().colspan) for a in fig.axes
             if a.get_visible() and a.get_subplotspec() is not None}
    return len(specs)


def _drawn(ax) -> int:
    return len(ax.lines) + len(ax.collections) + len(ax.patches) + len(ax.images)


def test_every_result_class_has_an_instance_here():
    assert not set(CLASSES) - set(FACTORIES), "add an instance of each to FACTORIES"
    assert {c.__name__ for c in RESULT_CLASSES} <= set(CLASSES)


@pytest.mark.parametrize("name", _names("base"))
def test_on_the_base(results, name):
    assert isinstance(results(name), Result)


@pytest.mark.parametrize("name", _names("frozen"))
def test_frozen(results, name):
    r = results(name)
    first = dataclasses.fields(r)[0].name
    with pytest.raises(dataclasses.FrozenInstanceError):
        setattr(r, first, None)


@pytest.mark.parametrize("name", _names("status"))
def test_status_and_message(results, name):
    r = results(name)
    ok = _status(r)
    assert isinstance(ok, bool) and ok, f"{name}: {r.message}"
    assert isinstance(r.message, str) and r.message and "\n" not in r.message


@pytest.mark.parametrize("name", _names("to_dict"))
def test_to_dict_is_json_safe(results, name):
    d = results(name).to_dict()
    text = json.dumps(d, allow_nan=False)  # raises on NaN/inf or a numpy type
    assert json.loads(text) == d  # and no tuple (it comes back a list)


def test_nan_becomes_null():
    from types import MappingProxyType

    from flapmech.results import jsonable

    assert jsonable({"a": float("nan"), "b": np.float64(np.inf), "c": np.array([1.0, np.nan]),
                     "d": (np.int64(2), np.bool_(True)), "e": MappingProxyType({"f": np.float32(0.5)})}) == {
        "a": None, "b": None, "c": [1.0, None], "d": [2, True], "e": {"f": 0.5}}


@pytest.mark.parametrize("name", _names("repr"))
def test_repr_is_short_and_says_the_status(results, name):
    text = repr(results(name))
    lines = text.splitlines()
    assert 2 <= len(lines) <= 6, text
    assert ("converged=" in lines[-1]) or ("feasible=" in lines[-1]), text
    assert max(len(line) for line in lines) < 160, text


@pytest.mark.parametrize("name", _names("plot"))
def test_plot_on_a_new_figure_on_one_axes_and_on_every_panel(results, name):
    """A new Figure by default, outside pyplot's figure manager; one Axes given gets the main panel;
    as many Axes as panels get one panel each; pyplot's state is never touched."""
    import matplotlib.pyplot as plt
    from matplotlib.figure import Figure

    r = results(name)
    before = plt.get_fignums()
    fig = r.plot()
    assert isinstance(fig, Figure)
    assert sum(_drawn(a) for a in fig.axes) > 0
    n = _panels(fig)

    one = Figure()
    main = one.add_subplot()
    assert r.plot(ax=main) is one
    assert _drawn(main) > 0

    every = Figure()
    axes = [every.add_subplot(n, 1, i + 1) for i in range(n)]
    assert r.plot(ax=axes) is every
    assert all(_drawn(a) > 0 for a in axes)
    assert plt.get_fignums() == before


def test_a_plot_refuses_a_number_of_axes_that_is_not_one_or_every_panel(results):
    from matplotlib.figure import Figure

    axes = Figure().subplots(2, 1)
    with pytest.raises(flapmech.InputError, match="one per panel"):
        results("SteadyState").plot(ax=axes)


@pytest.mark.parametrize("name", _names("xarray", WITH_AXIS))
def test_to_xarray_where_there_is_an_axis(results, name):
    ds = results(name).to_xarray()
    assert ds.sizes and all(size > 0 for size in ds.sizes.values())


def test_to_dict_reports_what_was_stored(results):
    """The optimizer's and the co-design's to_dict read what the result holds (the mass budget, the
    gear ratio, the linkage's summary), the same numbers however often it is called."""
    opt, co = results("OptimizationResult"), results("CoDesignResult")
    d = opt.to_dict()
    assert d["mass_budget_kg"] == opt.mass_budget_kg and d["gear_ratio"] == opt.gear_ratio
    assert co.to_dict()["linkage"] == co.linkage_summary
    assert opt.to_dict() == d


def test_the_input_power_is_the_air_and_the_losses(results):
    """Input = air + losses over the orbit's period, where the losses include the lock's capture
    impulses (the orbit stores no energy from one period to the next)."""
    ss = results("SteadyState")
    assert ss.mean_input_power_W == pytest.approx(ss.mean_aero_power_W + ss.mean_loss_power_W, rel=1e-6)


def test_method_is_a_strategy_object():
    with pytest.raises(flapmech.InputError, match="strategy object"):
        flapmech.optimize.optimize(method="simultaneous")
    assert isinstance(flapmech.optimize.method_named("iterative"), flapmech.optimize.Iterative)
    with pytest.raises(flapmech.InputError, match="not allowed"):
        flapmech.optimize.method_named("newton")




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


# --------------------------------------------------------------------------- one vocabulary
#: Results of one periodic orbit or one run in time: their arrays are time histories.
ORBITS = ("Simulation", "SteadyState", "DriveTrainSteadyState", "AeroLoads", "LinkageLoads")
#: Results along a swept parameter: their arrays hold one value per point of the sweep.
SWEEPS = ("FrequencyResponse", "DriveTrainSweep")
#: Names where max/min is part of the quantity's own name (docs/model-reference.md, "Names").
OWN_NAMES = {"floquet_max_abs", "alpha_max_lift_rad", "transmission_angle_min_rad", "transmission_angle_max_rad"}


def _quantities(r, prefix=""):
    """(name, value) of a result's fields and properties, and of the records nested in it (a wing's cycle)."""
    names = [f.name for f in dataclasses.fields(r)]
    names += [n for n, v in vars(type(r)).items() if isinstance(v, property) and not n.startswith("_")]
    for n in names:
        v = getattr(r, n)
        if dataclasses.is_dataclass(v) and not isinstance(v, type) and not isinstance(v, Result):
            yield from _quantities(v, prefix)
        elif isinstance(v, (float, int, np.floating, np.integer, np.ndarray)) and not isinstance(v, bool):
            yield n, v


def _kind(v):
    return "array" if isinstance(v, np.ndarray) and v.size > 1 else "scalar"


def test_one_name_one_meaning_on_every_orbit(results):
    """On results of one orbit a name is always a time history or always a cycle value (a mean, an
    extreme, a constant): ``input_power_W`` is the history, ``mean_input_power_W`` its cycle mean."""
    kinds: dict = {}
    for cls in ORBITS:
        for n, v in _quantities(results(cls)):
            kinds.setdefault(n, set()).add((_kind(v), cls))
    both = {n: sorted(k) for n, k in kinds.items() if len({kind for kind, _ in k}) > 1}
    assert not both


def test_a_sweep_names_its_points_as_an_orbit_names_its_cycle(results):
    """Every per-point quantity of a sweep is a cycle value some orbit result carries under the same
    name (flags, the orbit's section state and the lists of frequencies aside)."""
    cycle = {n for cls in ORBITS for n, v in _quantities(results(cls)) if _kind(v) == "scalar"}
    axes = {"frequency_hz", "floquet_frequency_hz", "section_time_s", "branch", "parameter_value"}
    for cls in SWEEPS:
        per_point = {n for n, v in _quantities(results(cls)) if _kind(v) == "array" and v.ndim == 1
                     and v.dtype.kind == "f" and not n.endswith("_frequencies_hz")}
        assert per_point - cycle - axes == set(), cls


def test_extremes_are_prefixes_and_peaks_belong_to_sweeps(results):
    """``max_rotation_deg`` (over time, one orbit), ``peak_frequency_hz`` (over a swept parameter)."""
    import re

    for cls in sorted(CLASSES):
        names = {n for n, _ in _quantities(results(cls))}
        infix = {n for n in names - OWN_NAMES if re.search(r".+_(max|min)(_|$)", re.sub(r"^(ideal|total)_", "", n))}
        assert not infix, f"{cls}: put max_/min_ first: {sorted(infix)}"
        if cls in ORBITS:
            peaks = {n for n in names if n.startswith("peak_")}
            assert not peaks, f"{cls}: an extreme over one orbit is max_, not peak_: {sorted(peaks)}"
