"""Long commands say what they are doing on stderr in a log too (stderr not a terminal): one line
per stage with the time since the command started; --json keeps stdout clean and --quiet silences them."""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
from pathlib import Path

LINE = re.compile(r"^flapmech: \[\s*(\d+\.\d) s\] (.+)$")


def _flapmech(*argv, cwd):
    exe = Path(sys.executable).parent / "flapmech"
    env = dict(os.environ, COLUMNS="80")
    return subprocess.run([str(exe), *argv], cwd=cwd, env=env, capture_output=True, text=True, timeout=900)


def _stages(stderr: str) -> list[tuple[float, str]]:
    return [(float(m.group(1)), m.group(2)) for m in map(LINE.match, stderr.splitlines()) if m]


#: The default mission searched from one start for three SLSQP iterations: every stage of the search
#: is passed through (its number of starts and iterations are not what is tested).
ONE_START = "[search]\nstarts = 1\nmax_iter = 3\nworkers = 1\n"

#: Two points of the wing-size study (examples/explore-wing-size.toml): the count of points done is
#: what the stage lines show.
TWO_POINTS = """name = "two-spans"
base = "default"
sampling = "grid"
[fixed]
aero.n_strips = 10
[parameters]
wing.span_m = {min = "150 mm", max = "160 mm", n = 2}
[compute]
kind = "steady"
frequency_hz = "9.2 Hz"
"""


def test_optimize_prints_its_stages_with_elapsed_time_in_a_pipe(tmp_path):
    (tmp_path / "one-start.toml").write_text(ONE_START)
    proc = _flapmech("optimize", "one-start.toml", "--out", "o.toml", "--json", cwd=tmp_path)
    assert proc.returncode in (0, 1), proc.stderr[-2000:]
    json.loads(proc.stdout)  # stdout is the JSON object alone
    stages = _stages(proc.stderr)
    texts = [t for _, t in stages]
    assert len(stages) >= 4, proc.stderr
    assert any(t.startswith("optimizing ") for t in texts)
    assert any("SLSQP" in t for t in texts) and any("transient re-check" in t for t in texts)
    times = [s for s, _ in stages]
    assert times == sorted(times) and times[-1] > 0.0
    assert not proc.stderr.count("\r")  # no redrawn bar in a log


def test_quiet_report_prints_no_stage_line_and_a_report_prints_them(cli, tmp_path):
    # in this process: pytest's captured stderr is not a terminal either
    spec = tmp_path / "two.toml"
    spec.write_text(TWO_POINTS)
    rc, _, err = cli("explore", str(spec), "--out", str(tmp_path / "s.nc"), "--quiet", "--scheduler", "serial")
    assert rc == 0, err[-2000:]
    assert not _stages(err)
    rc, _, err = cli("explore", str(spec), "--out", str(tmp_path / "t.nc"), "--scheduler", "serial")
    texts = [t for _, t in _stages(err)]
    assert rc == 0 and any("points" in t for t in texts) and texts[-1].endswith("/ 2"), err
