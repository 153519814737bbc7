"""The append-only journal of a study run: nothing finished is lost, nothing is computed twice.

One JSON object per line. The first line is the header (the spec's hash and text); each later
line is one finished point (``"id"`` and its record). A batch's lines are written in one
``write``, flushed and fsync'ed before the run moves on, so a run killed at any instant (even by
SIGKILL) leaves every reported point on disk and at most one torn last line, which the next run
cuts off. An exclusive ``flock`` keeps two runs from writing the same journal; the kernel drops
it when the process dies. A complete line that is not a point record (a file edited or damaged
by hand) is listed in :attr:`Journal.bad_lines` with its line number and the point is not taken
as finished: the run computes it again.
"""

from __future__ import annotations

import fcntl
import json
import os
from pathlib import Path

from flapmech.errors import InputError

MAGIC = "flapmech-explore-journal"


def journal_path(out: Path) -> Path:
    """The journal beside the results file: ``RESULTS.nc`` -> ``RESULTS.nc.journal``."""
    return out.with_name(out.name + ".journal")


class Journal:
    """An open journal. Use :meth:`open`; ``records`` maps point id -> record of finished points."""

    def __init__(self, path: Path, fh, header: dict, records: dict[int, dict], duplicates: int,
                 bad_lines: tuple = ()):
        self.path = path
        self._fh = fh
        self.header = header
        self.records = records
        self.duplicates = duplicates
        self.bad_lines = bad_lines  # (line number from 1, what is wrong with it) of each line not taken

    @classmethod
    def open(cls, path, header: dict, *, changed_message, check=None) -> "Journal":
        """Open ``path`` for appending, creating it with ``header``, or resume it.

        An existing journal whose header has another ``spec_hash`` is refused with
        ``InputError(changed_message(old_header))``. ``check(record)`` returns what is wrong with
        a parsed point line (a str) or None; a line that does not parse, is not an object with an
        integer ``id``, or fails ``check`` is left out of :attr:`records` and listed in
        :attr:`bad_lines`.
        """
        path = Path(path)
        fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
        fh = os.fdopen(fd, "r+b", buffering=0)
        try:
            fcntl.flock(fh.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            fh.close()
            raise InputError("another flapmech explore run is writing this study; wait for it or stop it",
                             source=str(path)) from None
        try:
            data = fh.read()
            end = data.rfind(b"\n") + 1  # everything after the last newline is a torn write
            lines = data[:end].splitlines()
            if end < len(data):
                fh.truncate(end)
                os.fsync(fh.fileno())
            fh.seek(end)
            if not lines:
                _write_all(fh, (json.dumps(header) + "\n").encode())
                os.fsync(fh.fileno())
                _fsync_dir(path.parent)
                return cls(path, fh, header, {}, 0)
            try:
                old = json.loads(lines[0])
            except json.JSONDecodeError:
                old = {}
            if old.get("kind") != MAGIC:
                raise InputError("is not a flapmech explore journal; move it away or use another --out",
                                 source=str(path))
            if old.get("spec_hash") != header.get("spec_hash"):
                raise InputError(changed_message(old))
            records: dict[int, dict] = {}
            dup = 0
            bad = []
            for number, ln in enumerate(lines[1:], start=2):
                why = _line_problem(ln, check)
                if isinstance(why, str):
                    bad.append((number, why))
                    continue
                rec = why
                i = int(rec["id"])
                if i in records:
                    dup += 1
                    continue
                records[i] = rec
            return cls(path, fh, old, records, dup, tuple(bad))
        except BaseException:
            fh.close()
            raise

    def append(self, records: list[dict]) -> None:
        """Write ``records`` durably (one write, fsync) and add them to :attr:`records`."""
        fresh = [r for r in records if int(r["id"]) not in self.records]
        if not fresh:
            return
        blob = "".join(json.dumps(r, allow_nan=True) + "\n" for r in fresh).encode()
        _write_all(self._fh, blob)
        os.fsync(self._fh.fileno())
        for r in fresh:
            self.records[int(r["id"])] = r

    def close(self) -> None:
        if not self._fh.closed:
            self._fh.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def _line_problem(line: bytes, check):
    """The parsed record of a point line, or (a str) what is wrong with it."""
    try:
        rec = json.loads(line)
    except (json.JSONDecodeError, UnicodeDecodeError, RecursionError) as err:
        return f"not JSON ({' '.join(str(err).split())[:80]})"
    if not isinstance(rec, dict):
        return f"a JSON {type(rec).__name__}, not a point record"
    i = rec.get("id")
    if isinstance(i, bool) or not isinstance(i, int):
        return f"its id is {i!r}, not an integer point number"
    why = check(rec) if check is not None else None
    return why if why else rec


def read_journal(path) -> tuple[dict, list[dict]]:
    """The header and every complete point line of a journal, in file order (duplicates kept)."""
    data = Path(path).read_bytes()
    lines = data[: data.rfind(b"\n") + 1].splitlines()
    header = json.loads(lines[0]) if lines else {}
    return header, [json.loads(ln) for ln in lines[1:]]


def _write_all(fh, blob: bytes) -> None:
    view = memoryview(blob)
    while view:
        view = view[fh.write(view):]


def _fsync_dir(d: Path) -> None:
    try:
        fd = os.open(d, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)
