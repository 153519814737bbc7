"""Fixtures every test file may ask for by name; shared plain functions are in tests/helpers.py."""

import flapmech  # noqa: F401  first: it pins the CPU-dispatching libraries before numpy loads
import matplotlib
import pytest

matplotlib.use("Agg")


@pytest.fixture(scope="session")
def design():
    import flapmech

    return flapmech.default_design()


@pytest.fixture(scope="session")
def hand_design():
    """The hand-estimated wing the default was optimized from (tests/data/hand_design.toml), for tests of its regime."""
    from pathlib import Path

    import flapmech

    return flapmech.load_design(Path(__file__).parent / "data" / "hand_design.toml")


@pytest.fixture(scope="session")
def mission():
    """The default mission (data/default_mission.toml)."""
    from flapmech.optimize import default_mission

    return default_mission()


@pytest.fixture
def cli(capsys):
    """``cli(*argv)``: ``flapmech ARGV`` in this process -> (exit status, stdout, stderr)."""
    from helpers import run_cli

    return lambda *argv: run_cli(capsys, argv)
