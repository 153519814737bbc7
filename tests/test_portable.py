"""One answer on every machine: the libraries that choose their code by CPU are pinned
(flapmech._portable), and the kernels' bits do not depend on which AVX2 CPU they are tuned for."""

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from flapmech import _portable

HERE = Path(__file__).parent
PINNABLE = {"avx2", "fma"} <= _portable._cpu_flags() and os.environ.get("FLAPMECH_NATIVE_BLAS") != "1"


@pytest.mark.skipif(not PINNABLE, reason="not an x86-64 CPU with AVX2 and FMA, or FLAPMECH_NATIVE_BLAS=1")
def test_the_test_process_runs_on_the_pinned_kernels():
    from numba.core import config

    assert _portable.blas_cores() == {"numpy": "Haswell", "scipy": "Haswell"}
    assert (config.CPU_NAME, config.CPU_FEATURES) == ("haswell", "")


@pytest.mark.skipif(not PINNABLE, reason="not an x86-64 CPU with AVX2 and FMA, or FLAPMECH_NATIVE_BLAS=1")
def test_import_pins_only_what_the_user_left_unset_and_only_before_numpy():
    keys = ("OPENBLAS_CORETYPE", "NPY_DISABLE_CPU_FEATURES", "NUMBA_CPU_NAME", "NUMBA_CPU_FEATURES",
            "OPENBLAS_NUM_THREADS")
    clean = {k: v for k, v in os.environ.items() if k not in keys + ("FLAPMECH_NATIVE_BLAS",)}
    show = f"import os, json; print(json.dumps([os.environ.get(k) for k in {keys!r}]))"

    def after(imports: str, **env) -> list:
        out = subprocess.run([sys.executable, "-c", f"{imports}; {show}"], capture_output=True, text=True,
                             env={**clean, **env}, check=True, timeout=300)
        return json.loads(out.stdout.strip().splitlines()[-1])

    pinned = ["Haswell", _portable._NUMPY_ABOVE_AVX2, "haswell", "", "2"]
    assert after("import flapmech") == pinned
    assert after("import flapmech", OPENBLAS_CORETYPE="Nehalem") == ["Nehalem", *pinned[1:]]
    assert after("import flapmech", NUMBA_CPU_NAME="generic") == [*pinned[:2], "generic", None, "2"]
    assert after("import flapmech", OPENBLAS_NUM_THREADS="3") == [*pinned[:4], "3"]
    assert after("import numpy, flapmech") == [None] * 5  # too late: numpy has read them
    assert after("import numba, flapmech") == [None] * 5
    assert after("import flapmech", FLAPMECH_NATIVE_BLAS="1") == [None] * 5
    # and the libraries take it: they report the kernel they were told to use
    out = subprocess.run([sys.executable, "-c", "import flapmech, json; print(json.dumps(flapmech._portable.blas_cores()))"],
                         capture_output=True, text=True, env={**clean, "OPENBLAS_CORETYPE": "Nehalem"}, check=True)
    assert json.loads(out.stdout.strip().splitlines()[-1]) == {"numpy": "Nehalem", "scipy": "Nehalem"}


#: SLSQP (scipy's, on scipy's OpenBLAS) on a bounded, constrained 8-variable Rosenbrock problem; prints
#: the threads OpenBLAS runs and the answer's bits.
_SLSQP = """
import ctypes, glob, json, os
import flapmech
import numpy as np
import scipy
from scipy.optimize import minimize, rosen, rosen_der
lib = glob.glob(os.path.join(os.path.dirname(scipy.__file__), os.pardir, "scipy.libs", "libscipy_openblas*.so"))
threads = ctypes.CDLL(lib[0]).scipy_openblas_get_num_threads() if lib else None
cons = [dict(type="ineq", fun=lambda x: 1.5 - x @ x, jac=lambda x: -2.0 * x),
        dict(type="eq", fun=lambda x: x[0] - 0.3 * x[-1], jac=lambda x: np.r_[1.0, np.zeros(6), -0.3])]
res = minimize(rosen, np.linspace(0.1, 0.9, 8), jac=rosen_der, method="SLSQP", constraints=cons,
               bounds=[(0.0, 1.0)] * 8, options=dict(maxiter=200, ftol=1e-12))
print(json.dumps([threads, [float(v).hex() for v in res.x]]))
"""


@pytest.mark.skipif(os.environ.get("FLAPMECH_NATIVE_BLAS") == "1", reason="FLAPMECH_NATIVE_BLAS=1")
def test_slsqp_takes_one_path_whatever_thread_count_the_environment_names():
    """OpenBLAS rounds SLSQP's subproblems otherwise on one thread than on two or more, and the
    optimizer's path through a flat optimum follows those bits. A machine's core count, a user's
    ``OMP_NUM_THREADS`` and dask.distributed (which sets it to 1, where unset, in the process that
    starts a LocalCluster) would each choose the thread count; after ``import flapmech`` OpenBLAS runs two,
    and the answer is the same bits under each."""
    clean = {k: v for k, v in os.environ.items() if k not in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS")}

    def run(**env):
        out = subprocess.run([sys.executable, "-c", _SLSQP], capture_output=True, text=True, env={**clean, **env},
                             check=True, timeout=300)
        return json.loads(out.stdout.strip().splitlines()[-1])

    one, two, unset = run(OMP_NUM_THREADS="1"), run(OMP_NUM_THREADS="2"), run()
    assert one[0] in (2, None) and two[0] in (2, None) and unset[0] in (2, None)  # None: no such library
    assert one[1] == two[1] == unset[1]


def test_kernels_tuned_for_another_avx2_cpu_give_the_same_bits(request, tmp_path):
    """The numbers the docs print come out of the compiled kernels, compiled for the pinned
    ``haswell`` target. Compiled instead for another AVX2 CPU (``skylake``: other scheduling and
    unrolling choices, the same 4-lane vectors and fused multiply-adds) they are bitwise the same,
    so what is left to depend on the CPU is the instruction set, which the pin fixes. The other
    process is the one tests/conftest.py started when the tests were collected, or one started here."""
    from portable_probe import ELSEWHERE, probe, start_elsewhere

    here = probe()
    proc = request.config.stash.get(ELSEWHERE, None) or start_elsewhere(str(tmp_path / "numba"))
    out, err = proc.communicate(timeout=900)
    assert proc.returncode == 0, f"the probe compiled for another CPU failed:\n{err[-3000:]}"
    there = json.loads(out.strip().splitlines()[-1])
    differ = {k: (here[k], there[k]) for k in here if here[k] != there[k]}
    assert not differ, f"tuned for another AVX2 CPU the kernels give other bits: {differ}"
