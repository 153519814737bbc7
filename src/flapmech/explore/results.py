"""Study results as an xarray Dataset, and their files (.nc, netCDF3 through scipy; .zarr).

A grid study has one dimension per parameter, named by its dotted design key, with the grid
values as coordinates. A sampled study (lhs, sobol) has a ``point`` dimension and the
parameters as variables along it. Every output is one wing, SI (angles in deg where the name
says so); ``status`` is one of ok / not_converged / invalid_design / error with its ``reason``.
"""

from __future__ import annotations

import datetime as _dt
import os
import shutil
from pathlib import Path

import numpy as np

from flapmech.errors import InputError
from flapmech.explore.evaluate import OUTPUTS, PEAK_OUTPUTS, output_names

SUFFIXES = (".nc", ".zarr")


def check_out_path(out: Path) -> None:
    """Refuse an ``--out`` that cannot take study results (suffix, folder, writable; see flapmech.files)."""
    from flapmech.files import check_output_file, check_output_folder

    out = Path(out)
    if out.suffix == ".zarr":
        check_output_folder(out, key="--out")
        try:
            import zarr  # noqa: F401
        except ImportError:
            raise InputError("writing .zarr needs the zarr package (pip install zarr); or use .nc",
                             key="--out") from None
    else:
        check_output_file(out, key="--out", suffixes=SUFFIXES, what="results file")


def assemble(study, records: dict[int, dict]):
    """The Dataset of a study from its point records (id -> record); missing points are NaN, status
    ``missing``."""
    import xarray as xr

    from flapmech import __version__

    n = study.n_points
    kind = study.compute.kind
    names = output_names(kind)
    meta = {**OUTPUTS, **PEAK_OUTPUTS}
    cols: dict[str, np.ndarray] = {}
    for name in names:
        k = meta[name][0]
        cols[name] = np.full(n, np.nan) if k == "f" else np.zeros(n, dtype=np.int32 if k == "i" else bool)
    cols["compute_time_s"] = np.full(n, np.nan)
    status = np.full(n, "missing", dtype=object)
    reason = np.full(n, "", dtype=object)
    for i, rec in records.items():
        if not 0 <= i < n:
            continue
        for name in names:
            v = rec.get(name)
            if v is None:  # JSON null: a NaN written by a strict encoder
                continue
            cols[name][i] = v
        cols["compute_time_s"][i] = rec.get("compute_time_s", np.nan)
        status[i] = rec.get("status", "error")
        reason[i] = rec.get("reason", "")

    shape = study.shape
    X = study.points()
    if study.is_grid:
        dims = study.keys
        coords = {p.key: (p.key, np.asarray(p.values), dict(units=p.unit or "1")) for p in study.parameters}
    else:
        dims = ("point",)
        coords = {"point": np.arange(n)}
    ds = xr.Dataset(coords=coords)
    ds["point_id"] = (dims, np.arange(n, dtype=np.int32).reshape(shape), dict(long_name="point id in the journal"))
    if not study.is_grid:
        for j, p in enumerate(study.parameters):
            ds[p.key] = (dims, X[:, j], dict(units=p.unit or "1", long_name="varied design parameter"))
    for name in names:
        k, unit, doc = meta[name]
        ds[name] = (dims, cols[name].reshape(shape), dict(units=unit, long_name=doc))
    ds["compute_time_s"] = (dims, cols["compute_time_s"].reshape(shape),
                            dict(units="s", long_name="time to compute the point"))
    ds["status"] = (dims, status.reshape(shape), dict(long_name="ok | not_converged | invalid_design | error"))
    ds["reason"] = (dims, reason.reshape(shape), dict(long_name="why a point is not ok"))
    counts = {s: int(np.sum(status == s)) for s in ("ok", "not_converged", "invalid_design", "error", "missing")}
    ds.attrs.update(
        title=f"flapmech design-space exploration: {study.name}",
        flapmech_version=__version__,
        created=_dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"),
        spec=study.text,
        spec_source=str(study.source),
        spec_hash=study.spec_hash,
        base_design=study.base_label,
        base_design_name=study.base.name,
        gravity_m_s2=float(study.base.environment.gravity_m_s2),
        sampling=study.sampling,
        compute=kind,
        parameters=",".join(study.keys),
        n_points=n,
        **{f"n_{s}": c for s, c in counts.items()},
    )
    if not study.is_grid:
        ds.attrs["seed"] = study.seed
    return ds


def write_results(ds, out: Path) -> Path:
    """Write ``ds`` to ``out`` (.nc or .zarr) atomically: a half-written file never replaces a good one."""
    out = Path(out)
    check_out_path(out)
    tmp = out.with_name(f".{out.name}.tmp{os.getpid()}")
    if out.suffix == ".nc":
        ds.to_netcdf(tmp, engine="scipy")  # netCDF3 classic: scipy's writer, no HDF5 needed
        with open(tmp, "rb") as fh:
            os.fsync(fh.fileno())
        os.replace(tmp, out)
    else:
        if tmp.exists():
            shutil.rmtree(tmp)
        ds.to_zarr(tmp, mode="w", consolidated=False)
        old = out.with_name(f".{out.name}.old{os.getpid()}")
        if out.exists():
            os.replace(out, old)
        os.replace(tmp, out)
        if old.exists():
            shutil.rmtree(old)
    return out


def open_results(path):
    """Load a results file written by :func:`write_results` (into memory; the file is closed).

    Anything else (a missing file, a folder that is not a .zarr store, a file that is not netCDF,
    a netCDF file that is not a study's results) is one :class:`InputError` line naming the file.
    """
    import xarray as xr

    p = Path(path)
    src = str(p)
    what = "study results (.nc or .zarr) written by `flapmech explore`"
    if not p.exists():
        raise InputError(f"file not found (expected {what})", source=src)
    if p.is_dir() and p.suffix != ".zarr":
        raise InputError(f"is a folder; expected {what}", source=src)
    try:
        if p.is_dir():
            with xr.open_zarr(p, consolidated=False) as ds:
                ds = ds.load()
        else:
            with open(p, "rb") as fh:
                magic = fh.read(4)
            if magic[:3] != b"CDF":
                kind = "an HDF5 (netCDF4) file" if magic == b"\x89HDF" else "not a netCDF3 file"
                raise InputError(f"is {kind}; expected {what}", source=src)
            with xr.open_dataset(p, engine="scipy") as ds:
                ds = ds.load()
    except InputError:
        raise
    except Exception as err:  # noqa: BLE001 -- whatever the readers raise, one line
        msg = " ".join(str(err).split())[:200]
        raise InputError(f"cannot be read as {what} ({type(err).__name__}: {msg})", source=src) from None
    if "spec_hash" not in ds.attrs or "status" not in ds:
        raise InputError(f"is a dataset but not {what} (no spec_hash attribute or status variable)", source=src)
    return ds
