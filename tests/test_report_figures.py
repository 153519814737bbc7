"""The report's figure files and the drawing sheets' PDF, checked against matplotlib and ezdxf drawing
them their own way: the same bytes."""

from __future__ import annotations

import matplotlib
import numpy as np
import pytest

from flapmech.build.drawings import link_part
from flapmech.build.sheets import compose, sheet_png, write_dxf, write_pdf
from flapmech.report.figures import PNG_DPI, mass_budget_figure, momentum_figure, save
from flapmech.style import legend_outside

matplotlib.use("Agg")


def _panels_with_outside_legends():
    from flapmech.results import draw_panels

    x = np.linspace(0.0, 360.0, 181)

    def top(ax):
        ax.plot(x, np.sin(np.radians(x)), label="a long label for the crank speed, in Hz")
        legend_outside(ax)

    def bottom(ax):
        ax.plot(x, 1e3 * np.cos(np.radians(x)), label="$\\Phi$ = 30°")
        ax.axhline(200.0, ls="--", label="weight")
        legend_outside(ax)

    fig, axes = draw_panels(None, (top, bottom), figsize=(8.5, 6), sharex=True)
    axes[-1].set_xlabel("crank angle (deg)")
    fig.suptitle("two panels, one title", fontsize=11)
    return fig


FIGURES = {
    "momentum": lambda: momentum_figure(0.2158, 1.2, (1.0, 0.1, 0.5)),
    "mass-budget": lambda: mass_budget_figure({"motor, gearbox": 5.3, "battery and control": 9.7, "wings": 5.0}),
    "panels": _panels_with_outside_legends,
}


@pytest.mark.parametrize("name", sorted(FIGURES))
def test_saved_figures_are_savefigs_own_bytes(name, tmp_path):
    """save() lays a figure out once per format and saves it with the layout off; savefig laying it
    out itself (with its extra draw) writes the same PNG and SVG."""
    fig = FIGURES[name]()
    engine = fig.get_layout_engine()
    png = save(fig, tmp_path, name)
    assert fig.get_layout_engine() is engine  # the figure keeps its layout engine

    ref = FIGURES[name]()
    with matplotlib.rc_context({"svg.hashsalt": "flapmech", "svg.fonttype": "path"}):
        ref.savefig(tmp_path / "ref.png", dpi=PNG_DPI, metadata={"Software": None})
        ref.savefig(tmp_path / "ref.svg", metadata={"Date": None, "Creator": None})
    assert png.read_bytes() == (tmp_path / "ref.png").read_bytes()
    assert png.with_suffix(".svg").read_bytes() == (tmp_path / "ref.svg").read_bytes()


def test_sheets_pdf_and_png_are_ezdxfs_own_drawing(tmp_path, monkeypatch):
    """The sheets' PDF and PNG, whose patches skip the data limits, are the bytes ezdxf's own
    matplotlib backend draws."""
    from ezdxf.addons.drawing.matplotlib import MatplotlibBackend

    import flapmech.build.sheets as sheets_module

    sheets = compose([link_part("crank", 12.0, 1.0, 3.0), link_part("coupler", 31.0, 1.0, 3.0)], vehicle="v",
                     issue="abc")
    dxf = write_dxf(sheets, tmp_path / "parts.dxf", vehicle="v", issue="abc")
    ours = write_pdf(dxf, sheets, tmp_path / "ours.pdf").read_bytes()
    our_png = sheet_png(dxf, sheets[0], tmp_path / "ours.png", dpi=50).read_bytes()
    monkeypatch.setattr(sheets_module, "_page_backend", MatplotlibBackend)
    assert ours == write_pdf(dxf, sheets, tmp_path / "ezdxf.pdf").read_bytes()
    assert our_png == sheet_png(dxf, sheets[0], tmp_path / "ezdxf.png", dpi=50).read_bytes()


def test_the_dxf_is_the_same_in_every_process(tmp_path):
    """The DXF's bytes do not depend on the string hash of the process that writes it."""
    import os
    import subprocess
    import sys

    code = ("import sys\nfrom flapmech.build.drawings import link_part\n"
            "from flapmech.build.sheets import compose, write_dxf\n"
            "s = compose([link_part('crank', 12.0, 1.0, 3.0)], vehicle='v', issue='abc')\n"
            "write_dxf(s, sys.argv[1], vehicle='v', issue='abc')\n")
    files = []
    for seed in range(8):  # two of these seeds put two CLASS entries the other way round in ezdxf's own order
        path = tmp_path / f"seed{seed}.dxf"
        subprocess.run([sys.executable, "-c", code, str(path)], check=True,
                       env={**os.environ, "PYTHONHASHSEED": str(seed)})
        files.append(path.read_bytes())
    assert all(f == files[0] for f in files)
