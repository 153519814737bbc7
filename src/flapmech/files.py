"""Files at the edges: every file flapmech reads or writes for a user goes through here.

A missing file, a folder where a file is expected (or a file where a folder is), a file that is
not text, a place that cannot be written: each becomes one :class:`~flapmech.errors.InputError`
line naming the path and what is wrong, before any work is done. Outputs are written beside
their destination under a temporary name and moved into place when complete
(:func:`atomic_output`, :func:`staged_folder`), so a failed or interrupted command leaves
nothing half-written behind.
"""

from __future__ import annotations

import contextlib
import os
import shutil
import tempfile
import tomllib
from pathlib import Path

from flapmech.errors import InputError

#: Input files larger than this are refused (design, mission, study, motor files are a few kB).
MAX_TEXT_BYTES = 8 * 1024 * 1024


def read_text(path, what: str = "a text file") -> str:
    """The UTF-8 text of ``path``; InputError (keyed by the path) if it is not a readable text file.

    ``what`` says what was expected, e.g. ``"a design TOML file"``.
    """
    p = Path(path)
    src = str(p)
    if not p.exists():
        raise InputError(f"file not found (expected {what})", source=src)
    if p.is_dir():
        raise InputError(f"is a folder, not a file; expected {what}", source=src)
    if not p.is_file():
        raise InputError(f"is not a regular file; expected {what}", source=src)
    try:
        size = p.stat().st_size
        if size > MAX_TEXT_BYTES:
            raise InputError(f"is {size / 2**20:.0f} MB, too large for {what}", source=src)
        data = p.read_bytes()
    except PermissionError:
        raise InputError("cannot be read (permission denied)", source=src) from None
    except OSError as err:
        raise InputError(f"cannot be read ({err.strerror or err})", source=src) from None
    if b"\x00" in data:
        raise InputError(f"is not a text file (binary data); expected {what}", source=src)
    try:
        return data.decode("utf-8-sig")  # a byte-order mark (some Windows editors write one) is dropped
    except UnicodeDecodeError:
        raise InputError(f"is not UTF-8 text; expected {what}", source=src) from None


def read_toml(path, what: str = "a TOML file") -> tuple[dict, str]:
    """``(table, text)`` of the TOML file ``path``, or one InputError line (missing, folder, binary, malformed)."""
    text = read_text(path, what)
    return toml_table(text, str(path), what), text


def toml_table(text: str, source: str, what: str = "a TOML file") -> dict:
    """The table of the TOML ``text`` read from ``source``, or one InputError line (empty, malformed)."""
    if not text.strip():
        raise InputError(f"is empty; expected {what}", source=source)
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        raise InputError(f"malformed TOML ({err}); expected {what}", source=source) from None
    except RecursionError:  # the parser recurses once per level of nested arrays or inline tables
        raise InputError(f"nests arrays or inline tables too deeply to read; expected {what}",
                         source=source) from None


def _label(p: Path, key: str | None) -> str:
    """How an error names an output: ``--out report`` (the option and the path) or the path."""
    return f"{key} {p}" if key else str(p)


def _probe_folder(folder: Path, src: str) -> None:
    """Refuse ``folder`` unless a file can be created in it (tried, not guessed from permissions)."""
    try:
        fd, name = tempfile.mkstemp(dir=folder, prefix=".flapmech-probe-")
    except OSError as err:
        raise InputError(f"cannot write in the folder {str(folder)!r} ({err.strerror or err})",
                         source=src) from None
    os.close(fd)
    os.unlink(name)


def check_output_file(path, key: str | None = None, suffixes=(), what: str = "file") -> Path:
    """``path`` as a Path after checking that a ``what`` can be written there.

    Refused: a folder, a suffix not in ``suffixes`` (when given; case-insensitive), a parent that
    does not exist or is not a folder, a folder in which nothing can be created.
    """
    p = Path(path)
    src = _label(p, key)
    if p.is_dir():
        example = f" such as {p / ('out' + suffixes[0])}" if suffixes else ""
        raise InputError(f"is a folder; give the name of a {what}{example}", source=src)
    if suffixes and p.suffix.lower() not in suffixes:
        raise InputError(f"unknown output type {p.suffix or '(none)'!r}; allowed {', '.join(suffixes)}",
                         source=src)
    parent = p.parent
    if not parent.exists():
        raise InputError(f"the folder {str(parent)!r} does not exist", source=src)
    if not parent.is_dir():
        raise InputError(f"{str(parent)!r} is a file, not a folder", source=src)
    if p.exists() and not p.is_file():
        raise InputError("exists and is not a regular file", source=src)
    _probe_folder(parent, src)
    return p


def check_output_folder(path, key: str | None = None) -> Path:
    """``path`` as a Path after checking that a folder can be made (or written) there."""
    p = Path(path)
    src = _label(p, key)
    if p.exists() and not p.is_dir():
        raise InputError("is a file; expected a folder (it would be created)", source=src)
    ancestor = p
    while not ancestor.exists():
        ancestor = ancestor.parent
    if not ancestor.is_dir():
        raise InputError(f"{str(ancestor)!r} is a file, not a folder", source=src)
    _probe_folder(ancestor, src)
    return p


@contextlib.contextmanager
def atomic_output(path):
    """Yield a temporary path beside ``path`` (same suffix) to write; move it onto ``path`` on success.

    On an exception the temporary file is removed and ``path`` is left as it was.
    """
    p = Path(path)
    tmp = p.with_name(f".{p.stem}.tmp{os.getpid()}{p.suffix}")
    try:
        yield tmp
        os.replace(tmp, p)
    finally:
        if tmp.exists():
            if tmp.is_dir():
                shutil.rmtree(tmp, ignore_errors=True)
            else:
                tmp.unlink()


def write_text(path, text: str, key: str | None = None) -> Path:
    """Write ``text`` to ``path`` (checked, atomically) and return the path."""
    p = check_output_file(path, key)
    with atomic_output(p) as tmp:
        tmp.write_text(text, encoding="utf-8")
    return p


def save_figure(fig, path, key: str | None = None, **kwargs) -> Path:
    """``fig.savefig`` to ``path`` atomically (the format from the suffix); returns the path."""
    p = check_output_file(path, key)
    with atomic_output(p) as tmp:
        fig.savefig(tmp, format=p.suffix.lstrip(".").lower() or None, **kwargs)
    return p


@contextlib.contextmanager
def staged_folder(path, key: str | None = None):
    """Yield a temporary folder beside ``path`` to write into; on success move its entries into
    ``path`` (created if missing; same-named entries replaced), on an exception remove it all."""
    p = check_output_folder(path, key)
    ancestor = p.parent
    while not ancestor.exists():
        ancestor = ancestor.parent
    stage = Path(tempfile.mkdtemp(dir=ancestor, prefix=f".{p.name}.tmp"))
    try:
        yield stage
        p.mkdir(parents=True, exist_ok=True)
        for entry in sorted(stage.iterdir()):
            dest = p / entry.name
            if dest.is_dir() and entry.is_dir():
                for sub in sorted(entry.rglob("*")):
                    target = dest / sub.relative_to(entry)
                    if sub.is_dir():
                        target.mkdir(parents=True, exist_ok=True)
                    else:
                        os.replace(sub, target)
            else:
                if dest.is_dir():
                    shutil.rmtree(dest)
                os.replace(entry, dest)
    finally:
        shutil.rmtree(stage, ignore_errors=True)
