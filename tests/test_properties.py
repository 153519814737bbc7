"""Property-based tests (hypothesis) of the input edges: the design, mission and study parsers and
the command line's numeric options.

Whatever keys, types, numbers and units a file holds, a parser either accepts it or refuses it
with one InputError line naming the key; it never raises anything else. Whatever it accepts
round-trips through the TOML writer (``design export``, ``mission export``) to an equal object.
A numeric option given any text gets exit status 0, 1 or 2 and, on 2, one error line, never a
traceback; values outside the allowed range always get status 2 before any work is done.
"""

import math
import tomllib

import pytest
from hypothesis import HealthCheck, given, settings
from helpers import run_cli
from hypothesis import strategies as st

from flapmech.design import SECTIONS, design_from_dict, design_to_toml
from flapmech.errors import InputError
from flapmech.explore.spec import study_from_dict
from flapmech.optimize.mission import _SECTIONS as MISSION_SECTIONS
from flapmech.optimize.mission import VARIABLE_NAMES, mission_from_dict, mission_to_toml

# derandomized: the same examples on every run (CI stays reproducible); raise max_examples locally to search
SETTINGS = settings(max_examples=150, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])

UNITS = ["", " mm", " m", " cm", " deg", " rad", " g", " kg", " Hz", " kHz", " N*m/rad", " g/m", " g/m**2",
         " kg*m**2", " s", " V", " mA*h", " furlong", " 1/0", " m/s**2", " kg/m**3", " %"]
finite = st.floats(allow_nan=False, allow_infinity=False, width=64)
numbers = st.one_of(finite, st.floats(), st.integers(min_value=-10**30, max_value=10**30),
                    st.floats(min_value=1e-9, max_value=1e3))
quantities = st.builds(lambda x, u: f"{x!r}{u}", numbers, st.sampled_from(UNITS))
scalars = st.one_of(numbers, quantities, st.booleans(), st.text(max_size=20), st.sampled_from(
    ["rectangular", "tapered", "elliptical", "paper", "hinge", "total", "inertia", "spar_membrane", "auto",
     "kp00", "peak-power", "iterative"]))
values = st.one_of(scalars, st.lists(scalars, max_size=3), st.dictionaries(st.text(max_size=5), scalars, max_size=2))


def _section_tables(sections: dict):
    """Tables of known sections with known and unknown keys and values of any type."""
    def table(cls):
        names = [f.name for f in cls.__dataclass_fields__.values()]
        return st.dictionaries(st.one_of(st.sampled_from(names), st.text(max_size=8)), values, max_size=4)

    return st.fixed_dictionaries({}, optional={name: table(cls) for name, cls in sections.items()})


def _one_line(err: InputError) -> None:
    text = str(err)
    assert text and "\n" not in text, repr(text)


@SETTINGS
@given(data=_section_tables(SECTIONS), extra=st.dictionaries(st.text(max_size=6), values, max_size=1),
       name=st.one_of(st.none(), st.text(max_size=12), st.integers()))
def test_design_parser_accepts_or_refuses_in_one_line(data, extra, name):
    raw = dict(data, **extra)
    if name is not None:
        raw["name"] = name
    try:
        d = design_from_dict(raw, source="f.toml")
    except InputError as err:
        _one_line(err)
        return
    back = design_from_dict(tomllib.loads(design_to_toml(d)))
    assert back == d


def _bounds():
    bound = st.one_of(scalars, st.lists(scalars, min_size=0, max_size=3), st.just("auto"))
    return st.dictionaries(st.one_of(st.sampled_from(VARIABLE_NAMES), st.text(max_size=6)), bound, max_size=3)


@SETTINGS
@given(data=_section_tables(MISSION_SECTIONS), bounds=st.one_of(st.none(), _bounds()))
def test_mission_parser_accepts_or_refuses_in_one_line(data, bounds):
    raw = dict(data)
    if bounds is not None:
        raw["bounds"] = bounds
    try:
        m = mission_from_dict(raw, source="m.toml")
    except InputError as err:
        _one_line(err)
        return
    back = mission_from_dict(tomllib.loads(mission_to_toml(m)))
    assert back == m


DESIGN_KEYS = [f"{s}.{f}" for s, cls in SECTIONS.items() for f in cls.__dataclass_fields__]
param = st.one_of(
    st.fixed_dictionaries({"min": scalars, "max": scalars}, optional={"n": values, "scale": values}),
    st.fixed_dictionaries({"values": st.lists(scalars, max_size=4)}),
    values)


@SETTINGS
@given(params=st.dictionaries(st.one_of(st.sampled_from(DESIGN_KEYS), st.text(max_size=10)), param, max_size=3),
       top=st.fixed_dictionaries({}, optional={"sampling": st.one_of(st.sampled_from(["grid", "lhs", "sobol"]), values),
                                               "points": values, "seed": values, "batch_size": values,
                                               "fixed": st.dictionaries(st.sampled_from(DESIGN_KEYS), scalars,
                                                                        max_size=2),
                                               "compute": st.dictionaries(st.sampled_from(
                                                   ["kind", "frequency_hz", "freq_min_hz", "freq_max_hz", "n_freq",
                                                    "x"]), scalars, max_size=3),
                                               "name": values, "base": st.sampled_from(["default", "nope.toml"])}))
def test_study_parser_accepts_or_refuses_in_one_line(params, top):
    raw = dict(top, parameters=params)
    try:
        study = study_from_dict(raw, source="s.toml")
    except InputError as err:
        _one_line(err)
        return
    assert study.n_points >= 1 and len(study.parameters) == len(params)


# --------------------------------------------------------------------------------------------
# Numeric options of the command line
# --------------------------------------------------------------------------------------------

def _bad_number(lo: float, hi: float, *, lo_open: bool = True, integer: bool = False):
    """Option text that is not a number in the allowed range: garbage, NaN, inf, or out of range."""
    out_of_range = st.one_of(st.floats(max_value=lo, allow_nan=False), st.floats(min_value=hi, allow_nan=False,
                                                                                   exclude_min=True))

    def allowed(text: str) -> bool:
        try:
            x = float(text)
        except ValueError:
            return False
        if integer and not (math.isfinite(x) and x == int(x)):
            return False
        return math.isfinite(x) and (lo < x if lo_open else lo <= x) and x <= hi

    texts = st.one_of(st.text(max_size=12), out_of_range.map(repr), st.sampled_from(["nan", "inf", "-inf", "", " "]),
                      st.integers().map(str) if integer else st.nothing())
    return texts.filter(lambda t: not allowed(t))


def _run(argv, capsys):
    """(exit status, the lines on stderr other than notes)."""
    rc, _, err = run_cli(capsys, argv)
    lines = [line for line in err.splitlines() if not line.startswith("flapmech: note:")]
    assert "Traceback" not in err
    return rc, lines


CLI = settings(max_examples=60, deadline=None, derandomize=True,
               suppress_health_check=[HealthCheck.function_scoped_fixture])


@CLI
@given(value=_bad_number(0.0, 1000.0))
def test_steady_freq_out_of_range_is_one_line(capsys, value):
    rc, lines = _run(["steady", f"--freq={value}"], capsys)
    assert rc == 2 and len(lines) == 1 and lines[0].startswith("flapmech: error: "), lines


@CLI
@given(cycles=_bad_number(0.0, 1e5))
def test_simulate_cycles_out_of_range_is_one_line(capsys, cycles):
    rc, lines = _run(["simulate", f"--cycles={cycles}"], capsys)
    assert rc == 2 and len(lines) == 1 and lines[0].startswith("flapmech: error: "), lines


@CLI
@given(points=_bad_number(1.0, 100000.0, lo_open=True, integer=True), lo=st.text(max_size=6))
def test_sweep_options_out_of_range_are_one_line(capsys, points, lo):
    rc, lines = _run(["sweep", "--freq-min=5", "--freq-max=6", f"--points={points}"], capsys)
    assert rc == 2 and len(lines) == 1, lines
    rc, lines = _run(["sweep", f"--freq-min={lo}", "--freq-max=0"], capsys)
    assert rc == 2 and len(lines) == 1, lines


@settings(CLI, max_examples=20)  # each accepted voltage builds a pint registry in motor_cmd (~0.3 s)
@given(voltage=st.text(max_size=12))
def test_motor_voltage_any_text(capsys, voltage):
    rc, lines = _run(["motor", f"--voltage={voltage}", "--json"], capsys)
    assert rc in (0, 2)
    if rc == 2:
        assert len(lines) == 1 and lines[0].startswith("flapmech: error: "), lines


@CLI
@given(starts=_bad_number(1, 1000, lo_open=False, integer=True), frames=_bad_number(2, 3600, lo_open=False,
                                                                                     integer=True))
def test_linkage_counts_out_of_range_are_one_line(capsys, starts, frames):
    for argv in (["linkage", f"--starts={starts}"], ["linkage", f"--frames={frames}"]):
        rc, lines = _run(argv, capsys)
        assert rc == 2 and len(lines) == 1, (argv, lines)


@CLI
@given(amplitude=_bad_number(0.0, 90.0), transmission=_bad_number(0.0, 90.0))
def test_linkage_angles_out_of_range_are_one_line(capsys, amplitude, transmission):
    rc, lines = _run(["linkage", f"--amplitude-deg={amplitude}"], capsys)
    assert rc == 2 and len(lines) == 1, lines
    rc, lines = _run(["linkage", "--transmission-angle-deg", transmission, "140"], capsys)
    assert rc == 2 and len(lines) == 1, lines


@CLI
@given(flywheel=_bad_number(-1e-300, 1e3), ripple=_bad_number(0.0, 10.0))
def test_drivetrain_options_out_of_range_are_one_line(capsys, flywheel, ripple):
    rc, lines = _run(["drivetrain", f"--flywheel={flywheel}"], capsys)
    assert rc == 2 and len(lines) == 1, lines
    rc, lines = _run(["drivetrain", f"--ripple-target={ripple}"], capsys)
    assert rc == 2 and len(lines) == 1, lines


@CLI
@given(frames=_bad_number(2, 1000, lo_open=False, integer=True), fps=_bad_number(1, 100, lo_open=False, integer=True),
       cycles=_bad_number(1.0, 1e4))
def test_animate_options_out_of_range_are_one_line(tmp_path_factory, capsys, frames, fps, cycles):
    out = tmp_path_factory.mktemp("anim") / "w.gif"
    for opt in (f"--frames={frames}", f"--fps={fps}", f"--cycles={cycles}"):
        rc, lines = _run(["animate", "--out", str(out), opt], capsys)
        assert rc == 2 and len(lines) == 1, (opt, lines)
        assert not out.exists()


@CLI
@given(weight=st.text(max_size=10), power=st.text(max_size=10), wings=st.integers(-5, 5), top=st.integers(-5, 5))
def test_explore_plot_options_any_text(tmp_path_factory, capsys, weight, power, wings, top):
    missing = tmp_path_factory.mktemp("ep") / "r.nc"
    rc, lines = _run(["explore-plot", str(missing), "--x", "a", "--y", "b", f"--weight={weight}",
                      f"--power={power}", f"--wings={wings}", f"--top={top}"], capsys)
    assert rc == 2 and len(lines) == 1 and lines[0].startswith("flapmech: error: "), lines


@pytest.mark.parametrize("argv", [["explore", "spec.toml", "--out", "r.nc", "--batch-size=0"],
                                  ["explore", "spec.toml", "--out", "r.nc", "--workers=0"]])
def test_explore_counts_out_of_range(tmp_path, monkeypatch, capsys, argv):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "spec.toml").write_text('[parameters]\n"wing.span_m" = {min = "100 mm", max = "160 mm", n = 2}\n')
    rc, lines = _run(argv, capsys)
    assert rc == 2 and len(lines) == 1, lines
    assert sorted(p.name for p in tmp_path.iterdir()) == ["spec.toml"]


def _motor_tables():
    from flapmech.actuator.motor.motor_file import KEYS
    from flapmech.actuator.motor.presets import _presets_table

    kp00 = _presets_table()["kp00"]
    keys = st.sampled_from(sorted(set(KEYS) | {"name", "notes"}))
    # the preset with some keys changed, dropped or added: near-valid tables reach the deeper checks
    return st.builds(lambda changes, drop: {k: v for k, v in {**kp00, **changes}.items() if k not in drop},
                     st.dictionaries(st.one_of(keys, st.text(max_size=6)), values, max_size=3),
                     st.sets(keys, max_size=2))


@SETTINGS
@given(table=_motor_tables())
def test_motor_file_parser_accepts_or_refuses_in_one_line(table):
    from flapmech.actuator.motor import MotorGearbox
    from flapmech.actuator.motor.motor_file import motor_from_table

    try:
        m = motor_from_table(table, "motor.toml", "motor")
    except InputError as err:
        _one_line(err)
        return
    assert isinstance(m, MotorGearbox) and m.curves(num=5).operating_points.peak_power_W > 0
