"""Design-space exploration: specs validate like designs, runs are parallel, resumable and lose nothing.

Small studies on a base design of 8 blade elements keep this file quick; the parallel runs use
real worker processes (a process pool and a dask.distributed LocalCluster of 2 workers). The base
is the hand-estimated wing (tests/data/hand_design.toml), not the embedded default: the studies'
ranges (span 0.11-0.15 m, K_f1 0.018-0.026 N m/rad, its resonance inside 6-12 Hz) are around it.
"""

from __future__ import annotations

import gc
import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

import flapmech
from flapmech.errors import InputError
from flapmech.explore import assemble, load_study, open_results, run_study
from flapmech.explore.analysis import best_designs, feasibility, pareto_mask
from flapmech.explore.journal import journal_path, read_journal
from flapmech.explore.schedulers import LocalCluster, Processes, SerialBackend

# outputs that must agree exactly between two runs of the same points (not the timing)
PHYSICS = ("frequency_hz", "flap_amplitude_deg", "max_rotation_deg", "mean_lift_N", "mean_input_power_W",
           "mean_aero_power_W", "floquet_max_abs", "stable", "converged", "wing_mass_kg", "iterations", "status",
           "reason")

GRID = """
base = "base.toml"
batch_size = {batch}
[parameters]
wing.span_m = {{min = "110 mm", max = "150 mm", n = {n_span}}}
springs.K_f1_Nm_per_rad = {{min = 0.018, max = 0.026, n = {n_k}}}
[compute]
kind = "steady"
frequency_hz = "9.2 Hz"
"""


@pytest.fixture(scope="module")
def study_dir(tmp_path_factory, hand_design):
    d = tmp_path_factory.mktemp("explore")
    flapmech.save_design(hand_design.replace(aero=dict(n_strips=8)), d / "base.toml")
    return d


def write_spec(folder: Path, name: str, text: str) -> Path:
    p = folder / name
    p.write_text(text)
    return p


def assert_same_points(a, b):
    for name in PHYSICS:
        np.testing.assert_array_equal(a[name].values, b[name].values, err_msg=name)


def cli(argv) -> int:
    """``flapmech ARGV`` in this process; returns the exit status."""
    from flapmech.cli import main

    return main(list(argv))


def explore_argv(*args) -> list[str]:
    """A fresh interpreter running the flapmech command line."""
    code = "import sys; from flapmech.cli import main; sys.exit(main(sys.argv[1:]))"
    return [sys.executable, "-c", code, *args]


@pytest.fixture(scope="module")
def serial_grid(study_dir):
    """A 3 x 2 grid computed in this process, the reference for the parallel runs."""
    spec = write_spec(study_dir, "grid.toml", GRID.format(batch=2, n_span=3, n_k=2))
    return run_study(load_study(spec), study_dir / "grid-serial.nc", scheduler="serial").dataset


# ------------------------------------------------------------------------------------------ specs

BAD_SPECS = {
    "unknown top key": ('base = "default"\nsamplin = "grid"\n[parameters]\nwing.span_m = {min=0.1, max=0.2, n=2}\n',
                        "samplin"),
    "unknown design key": ('[parameters]\nwing.spam_m = {min=0.1, max=0.2, n=2}\n', "parameters.wing.spam_m"),
    "unknown section": ('[parameters]\nwings.span_m = {min=0.1, max=0.2, n=2}\n', "parameters.wings.span_m"),
    "min above max": ('[parameters]\nwing.span_m = {min="200 mm", max="100 mm", n=3}\n', "min < max"),
    "one grid value": ('[parameters]\nwing.span_m = {min=0.1, max=0.2, n=1}\n', "parameters.wing.span_m.n"),
    "wrong unit": ('[parameters]\nwing.span_m = {min="10 kg", max=0.2, n=2}\n', "wrong unit"),
    "n in lhs": ('sampling = "lhs"\npoints = 4\n[parameters]\nwing.span_m = {min=0.1, max=0.2, n=2}\n', "points"),
    "lhs without points": ('sampling = "lhs"\n[parameters]\nwing.span_m = {min=0.1, max=0.2}\n', "points"),
    "bad sampling": ('sampling = "random"\n[parameters]\nwing.span_m = {min=0.1, max=0.2, n=2}\n', "sampling"),
    "choice varied": ('[parameters]\naero.model = {min=0, max=1, n=2}\n', "aero.model"),
    "bad compute": ('[parameters]\nwing.span_m = {min=0.1, max=0.2, n=2}\n[compute]\nkind = "fast"\n', "compute.kind"),
    "peak without range": ('[parameters]\nwing.span_m = {min=0.1, max=0.2, n=2}\n[compute]\nkind = "peak"\n',
                           "freq_min_hz"),
    "missing base": ('base = "nowhere.toml"\n[parameters]\nwing.span_m = {min=0.1, max=0.2, n=2}\n', "base"),
    "no parameters": ('base = "default"\n', "parameters"),
    "fixed out of range": ('[fixed]\naero.n_strips = 0\n[parameters]\nwing.span_m = {min=0.1, max=0.2, n=2}\n',
                           "fixed.aero.n_strips"),
}


@pytest.mark.parametrize("case", sorted(BAD_SPECS))
def test_a_bad_spec_names_the_file_and_the_key(tmp_path, case):
    text, needle = BAD_SPECS[case]
    spec = write_spec(tmp_path, "bad-spec.toml", text)
    with pytest.raises(InputError) as err:
        load_study(spec)
    msg = str(err.value)
    assert "bad-spec.toml" in msg and needle in msg and "\n" not in msg


def test_a_bad_spec_on_the_command_line_is_one_line_and_status_2(tmp_path, study_dir, capsys):
    spec = write_spec(tmp_path, "bad.toml", BAD_SPECS["unknown design key"][0])
    rc = cli(["explore", str(spec), "--out", str(tmp_path / "r.nc")])
    err = capsys.readouterr().err
    assert rc == 2 and len(err.strip().splitlines()) == 1 and "bad.toml" in err and "wing.spam_m" in err
    ok = write_spec(study_dir, "ok.toml", GRID.format(batch=2, n_span=2, n_k=2))
    rc = cli(["explore", str(ok), "--out", str(tmp_path / "r.nc"), "--scheduler", "threads"])
    err = capsys.readouterr().err
    assert rc == 2 and "--scheduler" in err and len(err.strip().splitlines()) == 1
    assert not journal_path(tmp_path / "r.nc").exists()  # refused before anything was written
    rc = cli(["explore", str(ok), "--out", str(tmp_path / "r.csv")])
    assert rc == 2 and ".nc" in capsys.readouterr().err


def test_units_and_dotted_keys_both_ways(tmp_path, study_dir):
    quoted = write_spec(tmp_path, "q.toml", 'base = "default"\n[parameters]\n"wing.span_m" = {min = "0.1 m", '
                                            'max = "140 mm", n = 3}\n')
    bare = write_spec(tmp_path, "b.toml", 'base = "default"\n[parameters]\nwing.span_m = {min = 0.1, max = 0.14, n = 3}'
                                          '\n# a comment changes nothing\n')
    a, b = load_study(quoted), load_study(bare)
    assert a.keys == b.keys == ("wing.span_m",)
    np.testing.assert_allclose(a.parameters[0].values, [0.1, 0.12, 0.14], rtol=1e-12)
    assert a.spec_hash == b.spec_hash  # the hash is of the normalized spec, not of its text
    c = load_study(write_spec(tmp_path, "c.toml", bare.read_text().replace("0.14", "0.15")))
    assert c.spec_hash != a.spec_hash


def test_grid_coordinates_and_sampled_point_dimension(tmp_path, study_dir):
    grid = load_study(write_spec(study_dir, "shape-grid.toml", GRID.format(batch=4, n_span=3, n_k=2)))
    ds = assemble(grid, {})
    assert ds["mean_lift_N"].dims == ("wing.span_m", "springs.K_f1_Nm_per_rad")
    assert ds["mean_lift_N"].shape == (3, 2)
    np.testing.assert_allclose(ds["wing.span_m"].values, [0.11, 0.13, 0.15], rtol=1e-12)  # SI, from "mm"
    np.testing.assert_allclose(ds["springs.K_f1_Nm_per_rad"].values, [0.018, 0.026])
    assert ds["wing.span_m"].attrs["units"] == "m"
    # point ids run in C order over the grid: the journal's ids map back to grid cells
    assert ds["point_id"].values.tolist() == [[0, 1], [2, 3], [4, 5]]
    assert set(ds["status"].values.ravel()) == {"missing"}

    for sampling in ("lhs", "sobol"):
        spec = write_spec(study_dir, f"shape-{sampling}.toml", f"""
base = "base.toml"
sampling = "{sampling}"
points = 8
seed = 3
[parameters]
wing.span_m = {{min = "110 mm", max = "150 mm"}}
springs.K_f1_Nm_per_rad = {{min = 0.015, max = 0.03, scale = "log"}}
""")
        st = load_study(spec)
        ds = assemble(st, {})
        assert ds["mean_lift_N"].dims == ("point",) and ds.sizes["point"] == 8
        span = ds["wing.span_m"].values
        k = ds["springs.K_f1_Nm_per_rad"].values
        assert span.shape == (8,) and np.all((0.11 <= span) & (span <= 0.15))
        assert np.all((0.015 <= k) & (k <= 0.03))
        np.testing.assert_array_equal(load_study(spec).points(), st.points())  # seeded
        if sampling == "lhs":  # a Latin hypercube puts one sample in each of the 8 strata of each axis
            strata = np.floor((span - 0.11) / 0.04 * 8).astype(int)
            assert sorted(strata) == list(range(8))


# ------------------------------------------------------------------------------------------ runs

def test_serial_run_writes_a_netcdf_with_provenance(serial_grid, study_dir, hand_design):
    ds = serial_grid
    assert ds.sizes == {"wing.span_m": 3, "springs.K_f1_Nm_per_rad": 2}
    assert set(ds["status"].values.ravel()) == {"ok"}
    assert np.all(ds["converged"].values) and np.all(ds["mean_lift_N"].values > 0)
    assert np.all(np.diff(ds["wing_mass_kg"].values, axis=0) > 0)  # a longer wing is heavier
    for name in ("flap_amplitude_deg", "max_rotation_deg", "mean_lift_N", "mean_input_power_W",
                 "mean_aero_power_W", "floquet_max_abs", "stable", "converged", "wing_mass_kg", "status", "reason"):
        assert name in ds, name
    assert ds.attrs["flapmech_version"] == flapmech.__version__
    assert "wing.span_m" in ds.attrs["spec"] and ds.attrs["created"]
    back = open_results(study_dir / "grid-serial.nc")
    assert_same_points(back, ds)
    # one point agrees with a direct call of the public API
    d = hand_design.replace(aero=dict(n_strips=8), wing=dict(span_m=0.13),
                                          springs=dict(K_f1_Nm_per_rad=0.026))
    ss = flapmech.steady_state(d, 9.2)
    pt = ds.sel({"wing.span_m": 0.13, "springs.K_f1_Nm_per_rad": 0.026}, method="nearest")
    assert float(pt["mean_lift_N"]) == ss.mean_lift_N
    assert float(pt["mean_input_power_W"]) == ss.mean_input_power_W


def test_local_cluster_equals_serial_point_by_point(serial_grid, study_dir):
    pytest.importorskip("distributed")
    spec = study_dir / "grid.toml"
    out = study_dir / "grid-cluster.nc"
    run = run_study(load_study(spec), out, scheduler=LocalCluster(2), batch_size=1)
    assert run.computed == 6 and run.workers == 2
    assert_same_points(run.dataset, serial_grid)
    _, recs = read_journal(journal_path(out))
    pids = {r["pid"] for r in recs}
    assert os.getpid() not in pids  # computed in the cluster's worker processes


def test_process_pool_equals_serial(serial_grid, study_dir):
    run = run_study(load_study(study_dir / "grid.toml"), None, scheduler=Processes(2), batch_size=1)
    assert_same_points(run.dataset, serial_grid)
    # the warm-up, then the points: two windows of the run's wall time, one after the other
    assert run.warmup_s > 0 and run.points_wall_s > 0
    assert run.warmup_s + run.points_wall_s <= run.elapsed_s
    assert run.steady_points_per_s > run.points_per_s
    assert run.points_compute_s == pytest.approx(float(run.dataset["compute_time_s"].sum()), rel=1e-12)


@pytest.mark.parametrize("where", [Processes(2), LocalCluster(2)], ids=["processes", "local"])
def test_the_warm_up_runs_once_on_every_worker_and_times_an_empty_task(where):
    if isinstance(where, LocalCluster):
        pytest.importorskip("distributed")
    from flapmech.explore.schedulers import open_backend

    backend = open_backend(where)
    try:
        warm = backend.warm_up(os.getpid)
        assert len(warm.results) == 2 and len(set(warm.results)) == 2 and os.getpid() not in warm.results
        assert 0 < warm.round_trip_s < warm.seconds
        # a warmed worker holds its modules out of the collector's reach; this process does not
        assert backend.submit((), fn=gc.get_freeze_count).result() > 0
        assert gc.get_freeze_count() == 0
    finally:
        backend.close()


def test_the_serial_warm_up_leaves_this_process_unfrozen():
    before = gc.get_freeze_count()
    SerialBackend().warm_up(os.getpid)
    assert gc.get_freeze_count() == before


def _whole_table(base, changes):
    """A design changed through its whole table, every section validated (the reference)."""
    d = base.to_dict()
    for key, v in changes.items():
        sec, name = key.split(".")
        d[sec][name] = v
    return flapmech.design_from_dict(d)


@pytest.mark.parametrize("which", ["hand", "default"])
def test_a_points_design_is_its_whole_table_validated(which, hand_design):
    """Numbers replaced in the sections they change give the design (and the refusal, word for word)
    that the whole table validated gives: in range, out of range, not finite, a fraction for an
    integer, several sections at once."""
    from flapmech.explore.spec import apply_changes

    base = hand_design if which == "hand" else flapmech.default_design()
    rng = np.random.default_rng(7)
    keys = ("wing.span_m", "wing.chord_m", "wing.taper_ratio", "springs.K_f1_Nm_per_rad", "springs.lock_angle_rad",
            "drive.amplitude_rad", "drive.frequency_hz", "aero.n_strips", "environment.air_density_kg_m3")
    odd = (math.nan, math.inf, -1.0, 0.0, 2.5, math.pi / 2, 20.5, 7.0, 0.5, 1e-3)
    cases = [{"aero.n_strips": 12.0}, {"springs.lock_angle_rad": math.pi / 2}, {"wing.span_m": 2.5},
             {"wing.span_m": 0.14, "springs.K_f1_Nm_per_rad": 0.03, "aero.n_strips": 8}]
    for _ in range(120):
        picked = rng.choice(len(keys), size=int(rng.integers(1, 4)), replace=False)
        cases.append({keys[k]: float(odd[rng.integers(len(odd))]) if rng.random() < 0.3
                      else float(getattr(getattr(base, keys[k].split(".")[0]), keys[k].split(".")[1]))
                      * float(rng.uniform(0.8, 1.2)) for k in picked})
    outcomes = set()
    for changes in cases:
        try:
            want = _whole_table(base, changes)
        except InputError as err:
            with pytest.raises(InputError) as got:
                apply_changes(base, changes)
            assert str(got.value) == str(err), changes
            outcomes.add("refused")
            continue
        got = apply_changes(base, changes)
        assert got == want and repr(got) == repr(want) and got.keys_from_file is None, changes
        for sec in got.SECTIONS:
            assert [type(v) for v in vars(getattr(got, sec)).values()] == \
                [type(v) for v in vars(getattr(want, sec)).values()], (changes, sec)
        outcomes.add("valid")
    assert outcomes == {"valid", "refused"}


def test_batches_cover_every_point_once_and_shrink_so_the_workers_end_together():
    """Task sizes for 1000 points on 2 workers: every point in exactly one task; the regular size
    while there is plenty, then smaller, never below the fewest the scheduler's cost allows; and the
    last 2 x 2 tasks carry about as many points each as the remaining, so no worker is left with a
    long task alone."""
    from flapmech.explore.schedulers import batch_size_for

    for fewest, most in ((1, 16), (5, 16), (16, 16)):
        left, sizes = 1000, []
        while left:
            sizes.append(batch_size_for(left, 2, fewest, most, regular=most))
            left -= sizes[-1]
        assert sum(sizes) == 1000 and max(sizes) == most
        assert all(k >= fewest for k in sizes[:-1]) and sizes == sorted(sizes, reverse=True)
        assert sizes[-1] <= max(fewest, 1) and sum(sizes[-4:]) <= 4 * max(fewest, 2)


def test_the_fewest_points_per_task_keep_the_scheduler_under_its_share():
    from flapmech.explore.schedulers import SCHEDULER_SHARE, fewest_points_per_task

    for round_trip, point in ((2e-3, 4e-3), (75e-3, 40e-3), (0.3e-3, 4e-3), (1e-6, 1.0)):
        k = fewest_points_per_task(round_trip, point)
        assert round_trip <= SCHEDULER_SHARE * k * point * (1 + 1e-12)
        assert k == 1 or round_trip > SCHEDULER_SHARE * (k - 1) * point
    assert fewest_points_per_task(float("nan"), 4e-3) == 1


def test_an_invalid_point_is_recorded_and_does_not_stop_the_study(tmp_path, study_dir):
    # spans up to 2.5 m: the design allows at most 2 m
    spec = write_spec(study_dir, "invalid.toml", """
base = "base.toml"
[parameters]
wing.span_m = {values = ["120 mm", "2.5 m"]}
""")
    ds = run_study(load_study(spec), None, scheduler="serial").dataset
    status = ds["status"].values.tolist()
    assert status == ["ok", "invalid_design"]
    reason = str(ds["reason"].values[1])
    assert "wing.span_m" in reason and "out of range" in reason
    assert np.isnan(ds["mean_lift_N"].values[1]) and not ds["converged"].values[1]
    assert ds["mean_lift_N"].values[0] > 0 and ds["reason"].values[0] == ""
    assert ds.attrs["n_invalid_design"] == 1 and ds.attrs["n_ok"] == 1


def test_a_changed_spec_is_refused_and_a_finished_study_is_not_recomputed(tmp_path, study_dir, capsys):
    spec = write_spec(study_dir, "changing.toml", """
base = "base.toml"
[parameters]
wing.span_m = {min = "110 mm", max = "150 mm", n = 2}
""")
    out = tmp_path / "changing.nc"
    first = run_study(load_study(spec), out, scheduler="serial")
    assert first.computed == 2
    again = run_study(load_study(spec), out, scheduler="serial")  # same command again: nothing to do
    assert again.computed == 0 and again.resumed == 2
    spec.write_text(spec.read_text().replace("150 mm", "160 mm"))
    with pytest.raises(InputError, match="different study spec"):
        run_study(load_study(spec), out, scheduler="serial")
    rc = cli(["explore", str(spec), "--out", str(out), "--scheduler", "serial"])
    err = capsys.readouterr().err
    assert rc == 2 and len(err.strip().splitlines()) == 1 and "different study spec" in err and "changing.nc" in err


def test_peak_studies_find_the_resonance(study_dir):
    spec = write_spec(study_dir, "peak.toml", """
base = "base.toml"
[parameters]
springs.K_f1_Nm_per_rad = {min = 0.018, max = 0.026, n = 2}
[compute]
kind = "peak"
freq_min_hz = 6.0
freq_max_hz = 12.0
n_freq = 9
""")
    ds = run_study(load_study(spec), None, scheduler="serial").dataset
    assert set(ds["status"].values) == {"ok"}
    fp = ds["peak_frequency_hz"].values
    assert np.all((6 < fp) & (fp < 12)) and fp[1] > fp[0]  # a stiffer spring resonates higher
    np.testing.assert_array_equal(ds["frequency_hz"].values, fp)  # the steady outputs are at the peak
    assert np.all(ds["flap_amplitude_deg"].values > 0) and "peak_amplitude_deg" in ds


# ------------------------------------------------------------------------------------------ kill and resume

def test_a_killed_run_resumes_without_losing_or_repeating_a_point(tmp_path, study_dir):
    spec = write_spec(study_dir, "kill.toml", GRID.format(batch=2, n_span=8, n_k=8))  # 64 points
    n = 64
    out = tmp_path / "kill.nc"
    jp = journal_path(out)
    argv = explore_argv("explore", str(spec), "--out", str(out), "--scheduler", "processes", "--workers", "2",
                        "--quiet")
    proc = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE, start_new_session=True)
    try:
        deadline = time.monotonic() + 60
        lines = 0
        while time.monotonic() < deadline and proc.poll() is None:
            lines = jp.read_bytes().count(b"\n") if jp.exists() else 0
            if lines >= 1 + 6:  # header and a few points
                break
            time.sleep(0.005)
        os.killpg(proc.pid, signal.SIGKILL)  # the run and its worker processes, at once
        proc.wait(timeout=30)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
    assert proc.returncode == -signal.SIGKILL
    header, before = read_journal(jp)
    assert 6 <= len(before) < n, "the run was not interrupted mid-way"
    assert not out.exists()
    # a write torn by the kill leaves a partial last line: the resumed run cuts it off
    with open(jp, "ab") as fh:
        fh.write(b'{"id": 63, "status": "o')

    res = subprocess.run(argv, capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, res.stderr
    assert f"{n - len(before)} computed, {len(before)} already done" in res.stdout

    header, recs = read_journal(jp)
    ids = [r["id"] for r in recs]
    assert len(ids) == len(set(ids)) == n  # every point journaled exactly once: none computed twice
    assert ids[: len(before)] == [r["id"] for r in before]  # what was finished was kept as it was
    resumed = open_results(out)
    reference = run_study(load_study(spec), None, scheduler="serial").dataset
    assert_same_points(resumed, reference)


# ------------------------------------------------------------------------------------------ analysis

def test_pareto_mask():
    lift = np.array([1.0, 2.0, 2.0, 3.0, np.nan, 0.5])
    power = np.array([1.0, 1.0, 2.0, 3.0, 0.1, 0.5])
    assert pareto_mask(lift, power).tolist() == [False, True, False, True, False, True]
    mass = np.array([0.1, 0.9, 0.1, 0.1, 0.1, 0.1])
    assert pareto_mask(lift, power, mass).tolist() == [True, True, True, True, False, True]


def test_feasibility_and_best_designs(serial_grid):
    ds = serial_grid
    fz = feasibility(ds, weight_kg=0.001, power_W=10.0)  # everything flies
    assert fz["feasible"].all()
    rows, any_feasible = best_designs(ds, weight_kg=0.001, power_W=10.0, top=3)
    assert any_feasible and len(rows) == 3
    assert [r["mean_input_power_W"] for r in rows] == sorted(r["mean_input_power_W"] for r in rows)
    fz = feasibility(ds, weight_kg=1.0)  # nothing lifts a kilogram
    assert not fz["feasible"].any()
    rows, any_feasible = best_designs(ds, weight_kg=1.0)
    assert not any_feasible and len(rows) == 6


def test_explore_plot_writes_a_png_for_grids_and_samples(tmp_path, study_dir, serial_grid, capsys):
    fig = tmp_path / "map.png"
    rc = cli(["explore-plot", str(study_dir / "grid-serial.nc"), "--x", "wing.span_m", "--y",
               "springs.K_f1_Nm_per_rad", "--out", str(fig), "--weight", "15 g"])
    out = capsys.readouterr().out
    assert rc == 0 and fig.stat().st_size > 10_000
    assert "best feasible designs" in out
    table = [line for line in out.splitlines() if not line.startswith("wrote ")]  # a path is as long as it is
    assert max(len(line) for line in table) <= 80, "the table fits 80 columns"
    assert "…" not in out, "no column is cut short"
    spec = write_spec(study_dir, "lhs.toml", """
base = "base.toml"
sampling = "lhs"
points = 6
[parameters]
wing.span_m = {min = "110 mm", max = "150 mm"}
springs.K_f1_Nm_per_rad = {min = 0.018, max = 0.026}
""")
    run_study(load_study(spec), tmp_path / "lhs.nc", scheduler="serial")
    rc = cli(["explore-plot", str(tmp_path / "lhs.nc"), "--x", "springs.K_f1_Nm_per_rad", "--y", "wing.span_m"])
    assert rc == 0 and (tmp_path / "lhs.png").stat().st_size > 10_000
    rc = cli(["explore-plot", str(tmp_path / "lhs.nc"), "--x", "wing.chord_m", "--y", "wing.span_m"])
    err = capsys.readouterr().err
    assert rc == 2 and "wing.chord_m" in err and len(err.strip().splitlines()) == 1


def test_the_shipped_example_is_a_valid_small_study():
    spec = Path(__file__).resolve().parents[1] / "examples" / "explore-wing-size.toml"
    st = load_study(spec)
    assert st.n_points == 9 and st.compute.frequency_hz == 9.2


def test_zarr_output_if_zarr_is_installed(tmp_path, study_dir, serial_grid):
    pytest.importorskip("zarr")
    run_study(load_study(study_dir / "grid.toml"), tmp_path / "g.zarr", scheduler="serial")
    ds = open_results(tmp_path / "g.zarr")
    assert ds.sizes["wing.span_m"] == 3


def test_journal_lines_are_json(study_dir, serial_grid):
    header, recs = read_journal(journal_path(study_dir / "grid-serial.nc"))
    assert header["kind"] == "flapmech-explore-journal" and len(header["spec_hash"]) == 64
    assert all(set(("id", "status", "reason", "mean_lift_N")) <= set(r) for r in recs)
    json.dumps(recs)  # plain values only


class _WorkerDied(Exception):
    pass


def _lethal_backend(lethal_id: int, other_failure: bool = False):
    """An in-process scheduler on which one point kills its worker (or the machinery fails)."""
    import concurrent.futures as cf

    class Lethal(SerialBackend):
        name = "fake"

        def __init__(self):
            super().__init__()
            self.submitted = []

        def submit(self, args):
            ids = list(args[3])
            self.submitted.append(ids)
            if lethal_id in ids:
                fut = cf.Future()
                fut.set_exception(RuntimeError("no scheduler") if other_failure else _WorkerDied("segfault"))
                return fut
            return super().submit(args)

        def is_worker_death(self, err):
            return isinstance(err, _WorkerDied)

    return Lethal()


def test_a_point_that_kills_its_worker_is_isolated_and_recorded(tmp_path, study_dir, serial_grid, monkeypatch):
    from flapmech.explore import run as run_mod

    backend = _lethal_backend(lethal_id=3)
    monkeypatch.setattr(run_mod, "open_backend", lambda scheduler: backend)
    run = run_study(load_study(study_dir / "grid.toml"), tmp_path / "lethal.nc", batch_size=3)
    ds = run.dataset
    status = ds["status"].values.ravel().tolist()
    assert status == ["ok"] * 3 + ["error"] + ["ok"] * 2
    assert "worker died" in str(ds["reason"].values.ravel()[3])
    assert [2, 3] in backend.submitted and [2] in backend.submitted  # the batch was split,
    assert [3] in backend.submitted  # and the point retried alone before it was blamed
    ok = ds["status"].values == "ok"
    np.testing.assert_array_equal(ds["mean_lift_N"].values[ok], serial_grid["mean_lift_N"].values[ok])


def test_a_failing_scheduler_stops_the_run_and_keeps_what_finished(tmp_path, study_dir, serial_grid, monkeypatch):
    from flapmech.explore import ExploreError
    from flapmech.explore import run as run_mod

    monkeypatch.setattr(run_mod, "open_backend", lambda scheduler: _lethal_backend(4, other_failure=True))
    out = tmp_path / "broken.nc"
    with pytest.raises(ExploreError, match="rerun to resume"):
        run_study(load_study(study_dir / "grid.toml"), out, batch_size=1)
    _, recs = read_journal(journal_path(out))
    assert sorted(r["id"] for r in recs) == [0, 1, 2, 3]
    monkeypatch.undo()
    run = run_study(load_study(study_dir / "grid.toml"), out, scheduler="serial")
    assert run.computed == 2 and run.resumed == 4
    assert_same_points(run.dataset, serial_grid)
