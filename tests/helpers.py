"""What several test files share: the command line run in-process, the one-line error check,
the hardening wing of the continuation tests, and
reading a report page (its sections, figures and printed numbers) as parsed HTML or in headless
Chromium.

Fixtures live in tests/conftest.py; these are plain functions (``from helpers import ...``).
"""

from __future__ import annotations

import math
import os
import re
import shutil
import subprocess
from html.parser import HTMLParser
from pathlib import Path

import pytest

from flapmech.report.html import get_nested


# --------------------------------------------------------------------------------------------
# A vehicle on a cell it hovers on
# --------------------------------------------------------------------------------------------

# A cell of narrow voltage span on which the default vehicle, started at its resonance, hovers
# a light weight on its stable resonant branch all the way down.
FLAT_CELL = dict(internal_resistance_ohm=0.02, cutoff_voltage_V=3.25, ocv_table=((0.0, 3.3), (1.0, 3.45)))
# ... on which the default vehicle hovers when switched on softly (the 2 s throttle ramp): from rest
# it runs off to the fast branch, which does not lift its weight.
SOFT_START = dict(mode="ramp")
FLAT_CELL_TOML = """name = "flat-cell"
[startup]
mode = "ramp"
[battery]
internal_resistance_ohm = 0.02
cutoff_voltage_V = 3.25
ocv_table = [[0.0, 3.3], [1.0, 3.45]]
"""
# The mission's masses without the control board: the built weight the flat cell hovers.
LIGHT_MISSION = "[vehicle]\ncontrol_mass_kg = 0\n"


# --------------------------------------------------------------------------------------------
# The command line
# --------------------------------------------------------------------------------------------

def run_cli(capsys, argv) -> tuple[int, str, str]:
    """``flapmech ARGV`` in this process: (exit status, stdout, stderr)."""
    from flapmech.cli import main

    rc = main(list(argv))
    out, err = capsys.readouterr()
    return rc, out, err


def assert_one_line_error(rc, err, *needles):
    """Exit status 2 and exactly one line on stderr, no traceback, holding every needle."""
    assert rc == 2, err
    lines = err.strip().splitlines()
    assert len(lines) == 1, f"expected one line on stderr, got:\n{err}"
    assert "Traceback" not in err
    for n in needles:
        assert n in lines[0], f"{n!r} not in {lines[0]!r}"


# --------------------------------------------------------------------------------------------
# A report page, parsed
# --------------------------------------------------------------------------------------------

class PageParser(HTMLParser):
    """Collects section ids, TOC links, images, internal links, ids and the reported numbers."""

    def __init__(self):
        super().__init__()
        self.sections, self.toc, self.imgs, self.hrefs, self.ids = [], [], [], [], set()
        self.nums: list[dict] = []
        self._num = None
        self._in_nav = False

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if "id" in a:
            self.ids.add(a["id"])
        if tag == "nav":
            self._in_nav = True
        if tag == "section":
            self.sections.append(a.get("id"))
        if tag == "a" and a.get("href", "").startswith("#"):
            self.hrefs.append(a["href"][1:])
            if self._in_nav:
                self.toc.append(a["href"][1:])
        if tag == "img":
            self.imgs.append(a)
        if tag == "span" and "num" in (a.get("class") or "").split():
            self._num = dict(key=a["data-key"], scale=float(a["data-scale"]), text="")

    def handle_endtag(self, tag):
        if tag == "nav":
            self._in_nav = False
        if tag == "span" and self._num is not None:
            self.nums.append(self._num)
            self._num = None

    def handle_data(self, data):
        if self._num is not None:
            self._num["text"] += data


def parse(html_text: str) -> PageParser:
    p = PageParser()
    p.feed(html_text)
    return p


_NUMBER = re.compile(r"^(-?\d+(?:\.(\d+))?)(?:[×x]10(-?\d+))?$")


def shown_matches(text: str, expected: float) -> bool:
    """Does the printed ``text`` (e.g. '1.50', '4.43×10-5') round ``expected``?"""
    t = text.strip().replace("\u2212", "-")
    m = _NUMBER.match(t)
    assert m, f"not a number as printed: {text!r}"
    mantissa, decimals, exponent = m.group(1), m.group(2) or "", int(m.group(3) or 0)
    shown = float(mantissa) * 10.0**exponent
    half_ulp = 0.5 * 10.0 ** (exponent - len(decimals))
    return abs(shown - expected) <= half_ulp * (1 + 1e-9) + 1e-300


def check_numbers(nums: list[dict], summary: dict) -> int:
    """Every number printed on the page rounds its value in the summary; returns how many."""
    bad = []
    for n in nums:
        value = get_nested(summary, n["key"])
        if isinstance(value, (bool, str)) or value is None:
            ok = n["text"].strip().lower() == str(value).lower()
        else:
            ok = shown_matches(n["text"], float(value) * n["scale"])
        if not ok:
            bad.append((n["key"], n["text"], value, n["scale"]))
    assert not bad, f"numbers in the page that do not match summary.json: {bad[:5]}"
    return len(nums)


def assert_figures_decoded(imgs: list[dict]) -> None:
    """Every image of a page Chromium loaded with :data:`PROBE` decoded to more than 100 x 100 px."""
    for img in imgs:
        w, h = (int(v) for v in img["data-natural"].split("x"))
        assert img["data-complete"] == "true" and w > 100 and h > 100, img.get("alt")


# --------------------------------------------------------------------------------------------
# A report page, in headless Chromium
# --------------------------------------------------------------------------------------------

#: Marks each image with its natural size once the page has loaded.
PROBE = """<script>
window.addEventListener('load', function () {
  var imgs = document.querySelectorAll('img');
  imgs.forEach(function (im) {
    im.setAttribute('data-natural', im.naturalWidth + 'x' + im.naturalHeight);
    im.setAttribute('data-complete', String(im.complete));
  });
  document.body.setAttribute('data-probe', 'done ' + imgs.length);
});
</script>"""


def chromium() -> str:
    """The browser: $FLAPMECH_CHROMIUM if set ("none" skips), else Debian's chromium on the PATH."""
    names = ("chromium", "chromium-browser", "google-chrome", "/usr/bin/chromium")
    override = os.environ.get("FLAPMECH_CHROMIUM")
    if override is not None:
        names = () if override.lower() in ("", "none") else (override,)
    for name in names:
        exe = shutil.which(name)
        if exe:
            return exe
    pytest.skip("headless Chromium not found: run `make chromium` as root (apt-get install chromium) "
                "to check the report in a browser")


def run_chromium(url: str, tmp: Path, *args: str) -> subprocess.CompletedProcess:
    cmd = [chromium(), "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
           "--disable-background-networking", "--disable-component-update", "--disable-sync",
           "--disable-extensions", "--hide-scrollbars", "--mute-audio", f"--user-data-dir={tmp / 'profile'}",
           *args, url]
    try:
        return subprocess.run(cmd, capture_output=True, text=True, timeout=90)
    except subprocess.TimeoutExpired:
        pytest.fail("chromium did not finish within 90 s")


def rendered_dom(html: str, tmp: Path, name: str = "probe.html") -> str:
    """The DOM of ``html`` after Chromium has loaded it (from ``tmp/name``) and run :data:`PROBE`."""
    probe = tmp / name
    probe.write_text(html.replace("</body>", PROBE + "</body>"), encoding="utf-8")
    proc = run_chromium(probe.as_uri(), tmp, "--virtual-time-budget=10000", "--dump-dom")
    assert proc.returncode == 0, proc.stderr[-2000:]
    return proc.stdout


#: The hardening (Duffing-like) wing: K_f1 (N m/rad), K_f2 (N m/rad^3), drive amplitude (rad).
HARDENING_K1, HARDENING_K3 = 0.02, 0.05
HARDENING_PHI0 = math.radians(3.0)


def hardening_wing(design):
    """theta alone (no coupling to rotation), K_f1 + K_f2 delta^3, thin air, no friction: the
    response bends right and folds twice. Returns (design, oscillator, flapping inertia J in kg m^2)."""
    from flapmech.dynamics.model import Oscillator

    d = design.replace(wing=dict(mass_model="inertia", wing_mass_kg=1e-4, com_chord_offset_m=0.0,
                                 Jx_kg_m2=2e-6, Jy_kg_m2=1e-8, Jz_kg_m2=2e-6, Jyz_kg_m2=0.0),
                       springs=dict(K_f1_Nm_per_rad=HARDENING_K1, K_f2_Nm_per_rad3=HARDENING_K3),
                       environment=dict(air_density_kg_m3=0.2), drive=dict(amplitude_rad=HARDENING_PHI0))
    J = 2e-6 + d.wing.holder_inertia_kg_m2
    return d, Oscillator.from_design(d, friction=False), J
