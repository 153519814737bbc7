"""``flapmech reproduce``: run the paper's method on the embedded default and write a report.

Output folder::

    report.html              one self-contained page (figures embedded), read top to bottom
    summary.json             every number the page reports, SI, nested by section
    figures/*.png, *.svg     each figure of the page
    design-default.toml      the design the report is about
    design-<name>.toml       the designs optimized at the motor's two operating points

Each step adds one section to the page (in the paper's reading order) and stores its numbers
through :meth:`flapmech.report.html.Page.num`, so page and JSON cannot disagree; the steps are in
:mod:`flapmech.report.sections`, :mod:`~flapmech.report.response`, :mod:`~flapmech.report.tables`,
:mod:`~flapmech.report.aero_models` and :mod:`~flapmech.report.codesign`, the run they share in
:mod:`flapmech.report.run`. The optimized designs are those of :func:`flapmech.optimize.paper_designs`.

The run is deterministic: no dates or timings in the files. On a machine with fork (Linux), the
work that needs nothing from the other steps starts first in worker processes and runs while the
steps write their sections: the co-design's starts (:func:`flapmech.report.codesign.submit_default_codesign`,
one process a start), the paper's two optimizations (one process each, with the optimizer's own
workers; the sections before the frequency response need neither) and the build page
(:func:`step_build`, in one process); the files are the same as when every step runs in this process.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

from flapmech.build.package import build_vehicle, write_package
from flapmech.build.page import write_build_page
from flapmech.optimize.optimizer import PAPER_OPERATING_POINTS
from flapmech.report.aero_models import step_aero_models
from flapmech.report.codesign import step_codesign, submit_default_codesign
from flapmech.report.html import Page, esc
from flapmech.report.response import step_frequency_response
from flapmech.report.run import Run, write_designs
from flapmech.report.sections import (step_aerodynamics, step_linkage, step_mission, step_momentum, step_motor,
                                      step_simulation)
from flapmech.report.tables import step_design_table, step_discrepancies, step_paper_numbers


def reproduce(out="flapmech-report", progress: bool | None = None) -> Path:
    """Write the report to the folder ``out`` and return the path of ``report.html``.

    Parameters
    ----------
    out : str or Path
        Output folder, created if missing; existing report files in it are overwritten.
    progress : bool, optional
        Print one line per step, with the time since the start, on stderr (``flapmech reproduce`` does
        unless --quiet). Default: only when stdout is a terminal.
    """
    import matplotlib

    matplotlib.use("Agg")
    from flapmech import __version__
    from flapmech.design import default_design

    if progress is None:
        progress = sys.stdout.isatty()
    out = Path(out)
    figdir = out / "figures"
    figdir.mkdir(parents=True, exist_ok=True)
    design = default_design()
    page = Page("flapmech: the resonant flapping mechanism, reproduced",
                f"The method of <i>Design and Optimization of a Biologically Inspired Flapping Mechanism for "
                f"Flapping Wing Micro Air Vehicles</i> run on flapmech's embedded design "
                f"<code>{esc(design.name)}</code>. flapmech {esc(__version__)}; written by "
                f"<code>flapmech reproduce</code>. One wing unless a number says otherwise; SI in "
                f"<code>summary.json</code>. The parts to build it from: <a href='build.html'>build page</a>.")
    page.store("meta.flapmech_version", __version__)
    page.store("meta.design_name", design.name)
    run = Run(out, figdir, page, design, progress)
    # independent of every section: started first, collected where the page needs them
    run.cache["codesign"] = submit_default_codesign()
    build = _InWorker(step_build, out, figdir, design)
    # the paper's two optimizations, each in its own process (with its own workers for its starts),
    # while the sections before the frequency response, which need neither, are written here
    optimizing = {op: _InWorker(_optimized_design, op) for op in PAPER_OPERATING_POINTS}
    run.cache["optimizing"] = optimizing

    steps = (("mission and mass budget", step_mission),
             ("aerodynamics (Fig. 5)", step_aerodynamics),
             ("aerodynamic models", step_aero_models),
             ("momentum theory (Eqs. 1-6)", step_momentum),
             ("motor and gearbox (Fig. 9)", step_motor),
             ("double four-bar (Fig. 8)", step_linkage),
             ("frequency response (Fig. 10)", step_frequency_response),
             ("time simulation (Fig. 6)", step_simulation),
             ("ideal-drive design vs co-designed vehicle", step_codesign),
             ("design table", step_design_table),
             ("the paper's numbers", step_paper_numbers),
             ("discrepancies", step_discrepancies))
    try:
        for label, step in steps:
            run.say(label)
            step(run)
        run.say("build page")
        run.files += build.result()
    finally:
        pending = run.cache.pop("codesign", None)
        if pending is not None:  # a step failed (or none needed it): stop its workers
            pending.cancel()
        for work in (build, *optimizing.values()):
            work.close()
    run.say("writing files")
    page.store("meta.optimized_designs", sorted(run.optimized()))
    write_designs(run)
    page.store("meta.files", sorted(run.files + ["report.html", "summary.json"]))
    (out / "summary.json").write_text(json.dumps(page.summary, indent=2, sort_keys=False) + "\n")
    report = out / "report.html"
    report.write_text(page.render(), encoding="utf-8")
    run.say("done")
    return report


class _InWorker:
    """``fn(*args)`` started now in a forked process and collected by :meth:`result`; run here when
    it is asked for where fork is not available (or this is a pool's worker)."""

    def __init__(self, fn, *args):
        import multiprocessing as mp

        from flapmech.explore.schedulers import ProcessBackend

        self.fn, self.args = fn, args
        self.pool = self.future = None
        if not mp.current_process().daemon:
            try:
                self.pool = ProcessBackend(1, start="fork")
                self.future = self.pool.submit(args, fn=fn)
            except (ValueError, OSError):
                self.close()
                self.future = None

    def result(self):
        return self.fn(*self.args) if self.future is None else self.future.result()

    def close(self) -> None:
        if self.pool is not None:
            self.pool.close(cancel=self.future is not None and not self.future.done())
            self.pool = None


def _optimized_design(op: str):
    """The default mission's design optimized at the motor's operating point ``op``, as
    :func:`flapmech.optimize.paper_designs` gives it."""
    from flapmech.optimize.optimizer import paper_result

    return paper_result(op).design


def step_build(out, figdir, design=None) -> list[str]:
    """The report's build page: solve, build and write ``build.html`` and its files under ``out``
    (the package's drawings and BOM in ``out/build/``); returns the files written, relative to ``out``."""
    import shutil

    pkg = build_vehicle(design)
    out = Path(out)
    files = write_package(pkg, out / "build")
    # the package's loads figure is the page's: copied, not drawn again
    png = Path(figdir) / "build-loads.png"
    for suffix in (".png", ".svg"):
        shutil.copyfile(out / "build" / f"loads{suffix}", png.with_suffix(suffix))
    page = write_build_page(pkg, out, png, out / "build" / "parts.svg")
    rel = [str(Path(f).relative_to(out)) for f in files]
    return rel + [f"figures/{png.name}", f"figures/{png.stem}.svg", page.name, "build-summary.json"]
