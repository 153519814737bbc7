"""The CLI's tables fit an 80-column terminal: shorter titles or wrapped cells, never a key or a
word cut to an ellipsis ("carbon_f…")."""

from __future__ import annotations

import pytest
from helpers import run_cli


@pytest.mark.parametrize("argv", [
    ["mission", "show"],
    ["design", "show"],
    ["motor"],
], ids=" ".join)
def test_table_fits_80_columns_without_truncation(argv, capsys, monkeypatch):
    """(``flapmech build``'s table: tests/test_build.py, which builds the default package by the command.)"""
    monkeypatch.setenv("COLUMNS", "80")
    rc, out, err = run_cli(capsys, argv)
    assert rc == 0, err
    assert "…" not in out, out
    wide = [line for line in out.splitlines() if len(line) > 80]
    assert not wide, wide


def test_mission_show_gives_every_dimensional_key_a_unit(capsys, monkeypatch):
    monkeypatch.setenv("COLUMNS", "80")
    rc, out, _ = run_cli(capsys, ["mission", "show"])
    assert rc == 0
    rows = {cells[0]: cells[1] for cells in ([c.strip() for c in line.strip("│").split("│")]
                                              for line in out.splitlines() if line.startswith("│"))}
    assert rows["vehicle.motor_mass_kg"] == "5 g"
    assert rows["requirements.max_flap_amplitude_rad"] == "90 deg"
    assert rows["bounds.span_m"] == "60 to 160 mm"
    # 22.1 g under the design's 9.81 m/s^2, in gram-force (9.80665 mN) and in mN
    assert rows["vehicle weight"] == f"{22.1 * 9.81 / 9.80665:.2f} gf = {22.1 * 9.81:.1f} mN" == "22.11 gf = 216.8 mN"
