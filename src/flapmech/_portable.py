"""The same floating-point answer on every x86-64 machine: pin the libraries that dispatch by CPU
and OpenBLAS's thread count.

Three things choose their machine code from the CPU they find, and so change the last bits of a
result from one machine to another (which an optimizer's path then amplifies):

- numba compiles the kernels for the host CPU. The blade-element strip sums are compiled with
  reassociation and contraction allowed (fast-math), so their order follows the vector width
  the compiler picks for that CPU (SSE2: 2 lanes, AVX2: 4, AVX-512: 8) and whether it fuses
  multiply-adds;
- OpenBLAS (numpy's and scipy's LAPACK: Newton's linear solves, SLSQP, the linkage synthesis)
  picks a kernel per CPU family: ``Haswell`` on AVX2 machines, ``SkylakeX`` on AVX-512 ones;
- numpy's ufuncs (``exp``, ``log``, ``sin``, ...) take AVX-512 code paths where the CPU has them.

And OpenBLAS starts as many threads as the machine has cores, or as ``OPENBLAS_NUM_THREADS`` /
``OMP_NUM_THREADS`` say (dask.distributed sets each that is unset to 1, in the process that
starts a LocalCluster, for its workers). On one thread scipy's SLSQP rounds otherwise than on two or more (2, 3, 4 and 8
give the same bits): the tutorial's camera optimization then ends 1e-4 apart in chord, J_h and
the springs, and its drive train's built weight at 256 mN instead of 254.1 mN.

:func:`pin` fixes all three on a machine with AVX2 and FMA (every x86-64 server and laptop of the
last decade) to what every such CPU runs alike: the kernels compiled for the ``haswell`` target
with no other features (``NUMBA_CPU_NAME``, ``NUMBA_CPU_FEATURES``; the cache is then the same
on every such machine), OpenBLAS's ``Haswell`` kernels and numpy's AVX2 paths; and OpenBLAS on
two threads on every machine (``OPENBLAS_NUM_THREADS=2``: the bits of every machine with two cores
or more; its matrices here are a few dozen rows, and the parallel work runs in processes). It only sets
environment variables the user has not set, and only helps before numpy and numba are first
imported (``import flapmech`` first; the ``flapmech`` command always does): the libraries read
them once, when they load. Child processes (the process pool, Dask workers) inherit them. Set
``FLAPMECH_NATIVE_BLAS=1`` to leave every library its own choice.
"""

from __future__ import annotations

import os
import sys

# numpy's dispatch targets above AVX2 (numpy >= 2.0 names; unknown names are ignored)
_NUMPY_ABOVE_AVX2 = "X86_V4 AVX512F AVX512CD AVX512_SKX AVX512_CLX AVX512_CNL AVX512_ICL AVX512_SPR"


def _cpu_flags() -> set[str]:
    try:
        with open("/proc/cpuinfo", encoding="ascii", errors="ignore") as fh:
            for line in fh:
                if line.startswith("flags"):
                    return set(line.split(":", 1)[1].split())
    except OSError:
        pass
    return set()


def pin() -> dict[str, str]:
    """Set the CPU-independent library choices that the user has not set; return what was set.

    OpenBLAS's thread count is set on every CPU; the CPU choices are not set off x86-64 or
    without AVX2 and FMA (those CPUs keep their libraries' own choices, and their last bits may
    differ). Nothing is set with ``FLAPMECH_NATIVE_BLAS=1`` or once numpy or numba is loaded (too
    late to take effect).
    """
    if os.environ.get("FLAPMECH_NATIVE_BLAS") == "1" or "numpy" in sys.modules or "numba" in sys.modules:
        return {}
    wanted = {"OPENBLAS_NUM_THREADS": "2"}
    if {"avx2", "fma"} <= _cpu_flags():
        wanted.update(OPENBLAS_CORETYPE="Haswell", NPY_DISABLE_CPU_FEATURES=_NUMPY_ABOVE_AVX2)
        if "NUMBA_CPU_NAME" not in os.environ and "NUMBA_CPU_FEATURES" not in os.environ:
            wanted.update(NUMBA_CPU_NAME="haswell", NUMBA_CPU_FEATURES="")
    done = {}
    for key, value in wanted.items():
        if key not in os.environ:
            os.environ[key] = value
            done[key] = value
    return done


def blas_cores() -> dict[str, str]:
    """The OpenBLAS kernel family numpy's and scipy's libraries run on (``{}`` if not found)."""
    import ctypes
    import glob

    import numpy
    import scipy

    out = {}
    for name, pattern, symbol in (
            ("numpy", os.path.join(os.path.dirname(numpy.__file__), os.pardir, "numpy.libs", "libscipy_openblas*.so"),
             "scipy_openblas_get_corename64_"),
            ("scipy", os.path.join(os.path.dirname(scipy.__file__), os.pardir, "scipy.libs", "libscipy_openblas*.so"),
             "scipy_openblas_get_corename")):
        for path in glob.glob(pattern):
            try:
                fn = getattr(ctypes.CDLL(path), symbol)
            except (OSError, AttributeError):
                continue
            fn.restype = ctypes.c_char_p
            out[name] = fn().decode()
    return out
