"""Fixtures every test file may ask for by name; shared plain functions are in tests/helpers.py."""

import os

import flapmech  # noqa: F401  first: it pins the CPU-dispatching libraries before numpy loads
import matplotlib
import pytest

matplotlib.use("Agg")

#: The kernels compiled for another CPU target (tests/test_portable.py), started in another process
#: once the tests are collected: a minute of one core, spent beside the suite's own process.
_ELSEWHERE_TEST = "test_kernels_tuned_for_another_avx2_cpu_give_the_same_bits"


@pytest.hookimpl(trylast=True)  # after -k / -m have deselected
def pytest_collection_modifyitems(config, items):
    if hasattr(config, "workerinput") or config.option.collectonly:
        return  # on pytest-xdist's workers the test starts its own, on the worker that runs it
    if any(item.name == _ELSEWHERE_TEST for item in items):
        from portable_probe import ELSEWHERE, start_elsewhere

        config.stash[ELSEWHERE] = start_elsewhere()


def pytest_unconfigure(config):
    from portable_probe import ELSEWHERE

    proc = config.stash.get(ELSEWHERE, None)
    if proc is not None:  # still running if the test did not run (-x, an interrupt)
        from portable_probe import stop

        stop(proc)


@pytest.fixture(autouse=True)
def _environment_kept():
    """Every test leaves ``os.environ`` as it found it. dask.distributed's Nanny sets
    ``OMP_NUM_THREADS``, ``OPENBLAS_NUM_THREADS``, ``MKL_NUM_THREADS`` and ``MALLOC_TRIM_THRESHOLD_``
    (those unset) in the process that starts a LocalCluster, and every command a later test runs (the documents'
    above all) inherits this process's environment: what they print would depend on which tests
    ran before them in the same process."""
    before = dict(os.environ)
    yield
    for key in set(os.environ) - set(before):
        del os.environ[key]
    for key, value in before.items():
        if os.environ.get(key) != value:
            os.environ[key] = value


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
