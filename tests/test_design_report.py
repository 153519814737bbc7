"""`flapmech report DESIGN`: the report for a user's design, checked as a reader sees it (like
tests/test_report.py checks `reproduce`: every number on the page equals summary.json, in headless
Chromium too), and checked against the design it is about."""

from __future__ import annotations

import json
import math

import pytest
from helpers import assert_figures_decoded, check_numbers, parse, rendered_dom

import flapmech
from flapmech.cli.app import run as cli
from flapmech.report.comparison import DESIGN_FREE, PAPER_VALUES

SECTIONS = ["mission", "aerodynamics", "momentum", "steady-state", "frequency-response", "simulation", "motor",
            "linkage", "drive-train", "design", "paper-numbers", "discrepancies"]


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("design-report")
    d = flapmech.default_design().replace(name="my tapered wing", wing=dict(planform="tapered", span_m=0.145,
                                                                            taper_ratio=0.5))
    path = tmp / "mine.toml"
    flapmech.save_design(d, path)
    out = tmp / "out"
    assert cli(["report", str(path), "--out", str(out), "--quiet"]) == 0
    html = (out / "report.html").read_text(encoding="utf-8")
    return dict(design=d, out=out, html=html, summary=json.loads((out / "summary.json").read_text()), tmp=tmp)


def test_sections_that_apply_to_any_design(built):
    p = parse(built["html"])
    assert p.sections == SECTIONS
    assert "optimized" not in built["summary"]  # the paper's own designs are reproduce's


def test_it_is_about_the_design_given(built):
    s, d = built["summary"], built["design"]
    assert s["meta"]["design_name"] == "my tapered wing"
    assert s["design"]["my_tapered_wing"]["wing"]["planform"] == "tapered"
    assert s["design"]["my_tapered_wing"]["wing"]["span_m"] == pytest.approx(0.145)
    ss = flapmech.steady_state(d)
    assert s["steady_state"]["mean_lift_N"] == pytest.approx(ss.mean_lift_N, rel=1e-9)
    assert s["steady_state"]["flap_amplitude_rad"] == pytest.approx(math.radians(ss.flap_amplitude_deg), rel=1e-9)
    # the lighter tapered wing on the default springs flaps past 90 deg and draws more than the motor's
    # share: both limits are warned of, on the page and in summary.json
    assert ss.flap_amplitude_deg > 90 and s["steady_state"]["power_to_budget"] > 1.005
    warns = s["steady_state"]["warnings"]
    assert len(warns) == 2 and "past 90 deg" in warns[0] and "share" in warns[1]
    assert built["html"].count("<b>Warning:</b>") == 2
    assert flapmech.load_design(built["out"] / "design-my-tapered-wing.toml") == d
    f = s["frequency_response"]["frequencies_hz"]
    assert min(f) < d.drive.frequency_hz < max(f)
    assert s["drive_train"]["resonant"]["converged"] is True


def test_paper_comparison_only_where_it_does_not_depend_on_the_design(built):
    rows = built["summary"]["paper_comparison"]
    expected = {pv.id for pv in PAPER_VALUES if pv.key.split(".")[0] in DESIGN_FREE}
    assert set(rows) == expected and expected


def test_page_matches_summary_and_is_self_contained(built):
    p = parse(built["html"])
    assert check_numbers(p.nums, built["summary"]) > 80
    assert all(img["src"].startswith("data:image/png;base64,") for img in p.imgs) and len(p.imgs) >= 9
    assert not set(p.hrefs) - p.ids


def test_browser_decodes_every_figure_and_shows_the_numbers(built):
    p = parse(rendered_dom(built["html"], built["tmp"]))
    assert len(p.imgs) == len(parse(built["html"]).imgs)
    assert_figures_decoded(p.imgs)
    assert check_numbers(p.nums, built["summary"]) > 80


def test_a_bad_design_file_is_one_line(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text('[wing]\nspan_m = "145 kg"\n')
    assert cli(["report", str(bad), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("flapmech: error: ") and "span_m" in err and err.count("\n") == 1
