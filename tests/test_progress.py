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


def test_optimize_prints_its_stages_with_elapsed_time_in_a_pipe(tmp_path):
    proc = _flapmech("optimize", "--out", "o.toml", "--json", cwd=tmp_path)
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


def test_quiet_report_prints_no_stage_line_and_a_report_prints_them(tmp_path):
    quiet = _flapmech("explore", str(Path(__file__).parents[1] / "examples" / "explore-wing-size.toml"),
                      "--out", "s.nc", "--quiet", "--scheduler", "serial", cwd=tmp_path)
    assert quiet.returncode == 0, quiet.stderr[-2000:]
    assert not _stages(quiet.stderr)
    loud = _flapmech("explore", str(Path(__file__).parents[1] / "examples" / "explore-wing-size.toml"),
                     "--out", "t.nc", "--scheduler", "serial", cwd=tmp_path)
    texts = [t for _, t in _stages(loud.stderr)]
    assert any("points" in t for t in texts) and texts[-1].endswith("/ 9"), loud.stderr
