"""Keep numba's on-disk cache of the compiled kernel consistent with its sources.

numba's ``cache=True`` keys a function's cache on its own file only: a change in a function it
calls from another module (a blade-element term, a lock rule, the drive train's model) leaves
the caller's cached machine code -- the integrator -- silently stale. Before any kernel is
loaded, this hashes every source file of the compiled kernel and, when the hash differs from
the one recorded with the cache, removes the package's numba cache files so that everything
recompiles once.
"""

from __future__ import annotations

import hashlib
from pathlib import Path

_ROOT = Path(__file__).resolve().parent
_STAMP = _ROOT / "__pycache__" / "numba-kernel-sources.sha256"


def _kernel_sources() -> list[Path]:
    # every module under the package that compiles with numba (a cheap text test)
    return sorted(p for p in _ROOT.rglob("*.py") if "njit" in p.read_text(encoding="utf-8", errors="ignore"))


def ensure_consistent() -> None:
    """Remove stale numba cache files when any kernel source changed since they were written."""
    try:
        h = hashlib.sha256()
        for p in _kernel_sources():
            h.update(str(p.relative_to(_ROOT)).encode())
            h.update(p.read_bytes())
        digest = h.hexdigest()
        if _STAMP.exists() and _STAMP.read_text().strip() == digest:
            return
        for pattern in ("*.nbi", "*.nbc"):
            for f in _ROOT.rglob(pattern):
                f.unlink(missing_ok=True)
        _STAMP.parent.mkdir(exist_ok=True)
        _STAMP.write_text(digest + "\n")
    except OSError:
        pass  # a read-only install: numba then keeps its cache elsewhere or none
