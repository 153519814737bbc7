import matplotlib
import pytest

matplotlib.use("Agg")


@pytest.fixture(scope="session")
def design():
    import flapmech

    return flapmech.default_design()


@pytest.fixture(scope="session")
def hand_design():
    """The pre-optimizer hand-estimated wing (tests/data/hand_design.toml), for tests of its regime."""
    from pathlib import Path

    import flapmech

    return flapmech.load_design(Path(__file__).parent / "data" / "hand_design.toml")
