"""Every input refused cleanly: one set of defaults, one line per bad path, nothing half-written.

Each case is what a new user might type; each must end with exit status 2 and exactly one line
``flapmech: error: ...`` on stderr that names the file (or the option and the file), and leave no
new file behind.
"""

import dataclasses
import math
import os

import pytest

from flapmech.cli import main
from flapmech.design import SECTIONS, Design, default_design, load_design
from flapmech.errors import InputError
from flapmech.optimize.mission import Bounds, Mission, default_mission, load_mission


# --------------------------------------------------------------------------------------------
# One set of defaults
# --------------------------------------------------------------------------------------------

def _same(a, b) -> bool:
    if isinstance(a, float) and isinstance(b, float):
        return math.isclose(a, b, rel_tol=1e-12, abs_tol=0.0)
    if dataclasses.is_dataclass(a) and type(a) is type(b):  # a part (the mission's cell): field by field
        return all(_same(getattr(a, f.name), getattr(b, f.name)) for f in dataclasses.fields(a)
                   if not f.name.startswith("_"))  # not its derived interpolants
    if isinstance(a, (tuple, list)) and isinstance(b, (tuple, list)):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b))
    return a == b


@pytest.mark.parametrize("make_default, build", [(default_design, Design), (default_mission, Mission)])
def test_field_defaults_are_the_embedded_default(make_default, build):
    """The dataclasses' defaults and the embedded default file are one set of numbers."""
    emb, code = make_default(), build()
    for f in dataclasses.fields(emb):
        if f.name in ("name", "keys_from_file"):
            continue
        a, b = getattr(emb, f.name), getattr(code, f.name)
        if isinstance(a, Bounds):
            assert a == b
            continue
        for g in dataclasses.fields(a):
            assert _same(getattr(a, g.name), getattr(b, g.name)), f"{f.name}.{g.name}"


def test_partial_design_fills_from_the_embedded_default(tmp_path):
    p = tmp_path / "partial.toml"
    p.write_text('[wing]\nspan_m = "100 mm"\n')
    d = load_design(p)
    ref = default_design()
    assert d.wing.span_m == pytest.approx(0.1)
    assert d.wing.chord_m == ref.wing.chord_m  # the default's 64 mm, not another set of defaults
    assert d.springs == ref.springs
    assert d.keys_from_file == frozenset({"wing.span_m"})


@pytest.mark.parametrize("text", ["", "# only a comment\n", 'name = "x"\n', "[wing]\n", "[wing]\n[springs]\n"])
def test_a_design_file_that_names_no_key_is_refused(tmp_path, text):
    p = tmp_path / "d.toml"
    p.write_text(text)
    with pytest.raises(InputError, match="is empty" if not text else "names no design key"):
        load_design(p)


def test_a_design_file_with_a_byte_order_mark_reads(tmp_path):
    p = tmp_path / "bom.toml"
    p.write_bytes(b"\xef\xbb\xbf[wing]\r\nspan_m = \"120 mm\"\r\n")
    assert load_design(p).wing.span_m == pytest.approx(0.12)


def test_a_mission_file_that_names_no_key_is_refused(tmp_path):
    p = tmp_path / "m.toml"
    p.write_text("# nothing but a comment\n")
    with pytest.raises(InputError, match="names no mission key"):
        load_mission(p)
    p.write_text('[vehicle]\npayload_mass_kg = "2 g"\n')
    m = load_mission(p)
    assert m.vehicle.payload_mass_kg == pytest.approx(0.002)
    assert m.keys_from_file == frozenset({"vehicle.payload_mass_kg"})
    assert m.search == default_mission().search


def test_cli_says_which_keys_came_from_the_file(tmp_path, capsys):
    p = tmp_path / "partial.toml"
    p.write_text('[springs]\nK_f1_Nm_per_rad = 0.03\n')
    assert main(["design", "show", str(p)]) == 0
    cap = capsys.readouterr()
    total = sum(1 for s in SECTIONS.values() for f in dataclasses.fields(s)
                if getattr(getattr(default_design(), [k for k, v in SECTIONS.items() if v is s][0]), f.name)
                is not None)
    assert f"gives 1 of {total} design keys" in cap.err
    row = next(line for line in cap.out.splitlines() if "springs.K_f1_Nm_per_rad" in line)
    assert "file" in row
    row = next(line for line in cap.out.splitlines() if "wing.span_m" in line)
    assert "default" in row
    import json

    assert main(["design", "show", str(p), "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["keys_from_file"] == ["springs.K_f1_Nm_per_rad"]


# --------------------------------------------------------------------------------------------
# Paths: one line, status 2, nothing left behind
# --------------------------------------------------------------------------------------------

@pytest.fixture
def files(tmp_path):
    (tmp_path / "empty.toml").write_text("")
    (tmp_path / "bin.toml").write_bytes(bytes(range(256)) * 4)
    (tmp_path / "latin1.toml").write_bytes('name = "caf\xe9"\n'.encode("latin-1"))
    (tmp_path / "folder.toml").mkdir()
    (tmp_path / "afile").write_text("not a folder\n")
    (tmp_path / "notes.nc").write_text("not netCDF\n")
    (tmp_path / "spec.toml").write_text('[parameters]\n"wing.span_m" = {min = "100 mm", max = "160 mm", n = 2}\n')
    import xarray as xr

    xr.Dataset({"flap_amplitude_deg": ("point", [1.0, 2.0])}).to_netcdf(tmp_path / "curve.nc", engine="scipy")
    return tmp_path


CASES = [
    # (argv with {d} for the folder, the words the line must contain)
    (["design", "validate", "{d}/empty.toml"], "is empty"),
    (["design", "validate", "{d}/bin.toml"], "not a text file"),
    (["design", "validate", "{d}/latin1.toml"], "not UTF-8"),
    (["design", "validate", "{d}/folder.toml"], "is a folder"),
    (["design", "validate", "{d}/missing.toml"], "file not found"),
    (["steady", "{d}/bin.toml"], "not a text file"),
    (["mission", "show", "{d}/bin.toml"], "not a text file"),
    (["mission", "show", "{d}/empty.toml"], "is empty"),
    (["motor", "{d}/bin.toml"], "not a text file"),
    (["motor", "{d}/folder.toml"], "is a folder"),
    (["explore", "{d}/bin.toml", "--out", "{d}/r.nc"], "not a text file"),
    (["explore", "{d}/spec.toml", "--out", "{d}/folder.toml"], "is a folder"),
    (["explore", "{d}/spec.toml", "--out", "{d}/r.csv"], "unknown output type"),
    (["explore", "{d}/spec.toml", "--out", "{d}/afile/r.nc"], "is a file, not a folder"),
    (["explore", "{d}/spec.toml", "--out", "{d}/notes.nc"], "not a netCDF3 file"),
    (["explore-plot", "{d}/empty.toml", "--x", "a", "--y", "b"], "not a netCDF3 file"),
    (["build", "{d}/bin.toml", "--out", "{d}/pkg"], "not a text file"),
    (["explore-plot", "{d}/notes.nc", "--x", "a", "--y", "b"], "not a netCDF3 file"),
    (["explore-plot", "{d}/folder.toml", "--x", "a", "--y", "b"], "is a folder"),
    (["explore-plot", "{d}/curve.nc", "--x", "a", "--y", "b"], "not study results"),
    (["explore", "{d}/spec.toml", "--out", "{d}/curve.nc"], "not study results"),
    (["reproduce", "--out", "{d}/afile"], "is a file; expected a folder"),
    (["reproduce", "--out", "{d}/afile/sub"], "is a file, not a folder"),
    (["design", "export", "--out", "{d}/folder.toml"], "is a folder"),
    (["design", "export", "--out", "{d}/nodir/x.toml"], "does not exist"),
    (["design", "export", "--out", "{d}/x.txt"], "unknown output type"),
    (["mission", "export", "--out", "{d}/folder.toml"], "is a folder"),
    (["optimize", "--out", "{d}/folder.toml"], "is a folder"),
    (["optimize", "--start", "{d}/bin.toml", "--out", "{d}/o.toml"], "not a text file"),
    (["simulate", "--plot", "{d}/folder.toml"], "is a folder"),
    (["simulate", "--plot", "{d}/fig.toml"], "unknown output type"),
    (["steady", "--plot", "{d}/nodir/f.png"], "does not exist"),
    (["sweep", "--freq-min", "5", "--freq-max", "6", "--out", "{d}/folder.toml"], "is a folder"),
    (["sweep", "--freq-min", "5", "--freq-max", "6", "--plot", "{d}/afile/f.png"], "is a file, not a folder"),
    (["motor", "--plot", "{d}/folder.toml"], "is a folder"),
    (["linkage", "--plot", "{d}/f.toml"], "unknown output type"),
    (["linkage", "--animate", "{d}/folder.toml"], "is a folder"),
    (["drivetrain", "--plot", "{d}/folder.toml"], "is a folder"),
    (["drivetrain-sweep", "--out", "{d}/folder.toml"], "is a folder"),
    (["drivetrain-sweep", "--out", "{d}/points.txt"], "unknown output type"),
    (["drivetrain-sweep", "--plot", "{d}/nodir/f.png"], "does not exist"),
    (["build", "{d}/empty.toml", "--out", "{d}/pkg"], "is empty"),
    (["animate", "--out", "{d}/nodir/w.gif"], "does not exist"),
]


@pytest.mark.parametrize("argv, words", CASES, ids=[" ".join(a[:2]) + f" ({w})" for a, w in CASES])
def test_bad_paths_get_one_line(files, capsys, argv, words):
    before = sorted(os.listdir(files))
    rc = main([a.format(d=files) for a in argv])
    err = capsys.readouterr().err
    lines = [line for line in err.splitlines() if not line.startswith("flapmech: note:")]
    assert rc == 2, err
    assert len(lines) == 1 and lines[0].startswith("flapmech: error: "), err
    assert words in lines[0], lines[0]
    assert str(files) in lines[0] or "--" in lines[0], lines[0]  # names the file (or option and file)
    assert sorted(os.listdir(files)) == before  # nothing half-written, no stray temporary


def test_an_unwritable_folder_is_refused_before_any_work(capsys):
    # /proc takes no new files, even for root (a permission bit would not stop root)
    assert main(["design", "export", "--out", "/proc/flapmech-test.toml"]) == 2
    assert "cannot write in the folder '/proc'" in capsys.readouterr().err


def test_reproduce_leaves_nothing_when_it_fails(tmp_path, monkeypatch, capsys):
    """A report that fails half-way leaves the output folder as it was (here: absent): the second
    step fails, after the first has drawn its figure and the co-design and build page have started."""
    import flapmech.report.reproduce as rep

    def boom(run):
        assert any(run.figdir.iterdir())  # the mass budget's figure, written by the first step
        raise InputError("stop here", key="test")

    monkeypatch.setattr(rep, "step_aerodynamics", boom)
    out = tmp_path / "report"
    assert main(["reproduce", "--out", str(out), "--quiet"]) == 2
    assert "stop here" in capsys.readouterr().err
    assert sorted(os.listdir(tmp_path)) == []


def test_an_atomic_write_keeps_the_old_file_on_failure(tmp_path):
    from flapmech.files import atomic_output

    p = tmp_path / "x.txt"
    p.write_text("old")
    with pytest.raises(RuntimeError):
        with atomic_output(p) as tmp:
            tmp.write_text("half")
            raise RuntimeError
    assert p.read_text() == "old"
    assert os.listdir(tmp_path) == ["x.txt"]


def test_compile_notice_in_logs_too_and_only_before_the_cache_exists(monkeypatch):
    import io
    import sys

    from flapmech.cli import progress

    class Tty(io.StringIO):
        def isatty(self):
            return True

    for tty, cached, said in ((True, False, True), (True, True, False), (False, False, True), (False, True, False)):
        err = Tty() if tty else io.StringIO()
        monkeypatch.setattr(sys, "stderr", err)
        monkeypatch.setattr(progress, "kernels_cached", lambda c=cached: c)
        progress.compile_notice()
        assert ("compiling the kernels once, about a minute" in err.getvalue()) == said


def test_a_yield_requirement_is_refused_by_the_ideal_drive(tmp_path, cli):
    # the ideal optimizer designs one nominal wing: it has no tolerances to hold a yield against
    m = tmp_path / "m.toml"
    m.write_text("[requirements]\nmin_yield = 0.9\n")
    rc, out, err = cli("optimize", str(m), "--drive", "ideal")
    assert rc == 2 and out == ""
    assert err.strip().splitlines()[-1].startswith(f"flapmech: error: {m}: requirements.min_yield: ")
