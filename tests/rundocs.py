"""Run the commands and code of a Markdown document and compare what they print with what it shows.

    python tests/rundocs.py README.md docs/tutorial.md            # check (what tests/test_docs.py does)
    python tests/rundocs.py --update docs/tutorial.md             # rewrite the shown outputs from a run
    FLAPMECH_DOCS_FRESH=1 python tests/rundocs.py README.md      # each flapmech a new interpreter

A document is run top to bottom in one fresh working directory (with ``examples/`` linked into it),
so a later block sees the files an earlier one wrote:

* ````` ```console ````` blocks: lines ``$ command`` run in bash (``flapmech`` from this checkout's
  environment, 80 columns, no colour; each ``flapmech`` a process forked from one that has imported
  the command line, tests/docserver.py); the lines after a command, up to the next ``$``, are what
  it must print (stdout and stderr together). A command must exit 0 unless the output shown ends
  with a ``flapmech: ...`` line (an error or a solver that did not converge, shown on purpose).
* ````` ```pycon ````` blocks: ``>>>`` examples run by doctest, one namespace per document.
* In shown outputs, a line ``...`` stands for any number of lines and ``...`` inside a line for any
  text: show the digits that are stable across machines and elide the rest (timings, noise).
* ``<!-- file: NAME -->`` before a block: the block (with elisions) must match the file NAME.
* ``<!-- edit: NAME -->`` before a ````` ```toml ````` block: set those keys in NAME, in their
  sections (what the text asks the reader to do by hand).
* ``<!-- figure: FILE -> docs/figures/X.png -->``: FILE must have been written by the run;
  ``--update`` copies it to the repository, so the image shown is the one the commands draw.
* ``<!-- not run: why -->`` before a block: shown but not run (``make install``). Any other
  ``sh``/``python`` block is an error: everything a reader may copy is run.

To add a command to the README or the tutorial, write it in a console block, run ``--update`` on
the file, then elide the digits that are not stable. ``tests/test_docs.py`` runs both documents.
"""

from __future__ import annotations

import contextlib
import difflib
import doctest
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DOCUMENTS = ("README.md", "docs/tutorial.md", "docs/calibration.md")
RUN_KINDS = ("console", "pycon")
UNRUN_KINDS = ("sh", "bash", "shell", "python", "py")
_CALLS_FLAPMECH = re.compile(r"(?:^|[\s;&|(])flapmech(?:\s|$)", re.M)
_DIRECTIVE = re.compile(r"<!--\s*(file|edit|not run|figure):\s*(.*?)\s*-->")


@dataclass
class Block:
    kind: str
    text: str
    line: int  # 1-based line of the opening fence
    start: int  # character offsets of the block's body in the document
    end: int
    directive: tuple[str, str] | None = None


@dataclass
class Result:
    problems: list[str] = field(default_factory=list)
    replacements: list[tuple[int, int, str]] = field(default_factory=list)  # (start, end, new body)
    figures: list[tuple[Path, Path]] = field(default_factory=list)
    commands: int = 0
    examples: int = 0
    seconds: dict = field(default_factory=dict)  # command or block -> wall time (s)


def parse(text: str) -> list[Block]:
    """The fenced blocks of ``text`` with the directive comment just before each (if any)."""
    blocks = []
    fence = re.compile(r"^```([\w-]*)[^\n]*\n(.*?)^```[ \t]*$", re.M | re.S)
    for m in fence.finditer(text):
        before = text[:m.start()].rstrip().rsplit("\n", 1)[-1]
        d = _DIRECTIVE.search(before)
        blocks.append(Block(m.group(1), m.group(2), text.count("\n", 0, m.start()) + 1, m.start(2), m.end(2),
                            (d.group(1), d.group(2)) if d else None))
    return blocks


def pattern(expected: str) -> re.Pattern:
    """A regex for ``expected``: whole-line ``...`` any lines, in-line ``...`` any text."""
    parts = []
    for line in expected.rstrip("\n").split("\n"):
        if line.strip() == "...":
            parts.append(r"(?:[^\n]*\n)*?")
        else:
            parts.append(".*?".join(re.escape(p) for p in line.rstrip().split("...")) + r"[ \t]*\n")
    return re.compile("".join(parts))


def matches(expected: str, actual: str) -> bool:
    return pattern(expected).fullmatch(_clean(actual)) is not None


def _clean(text: str) -> str:
    lines = [line.rstrip() for line in text.replace("\r\n", "\n").split("\n")]
    while lines and not lines[-1]:
        lines.pop()
    return "\n".join(lines) + "\n" if lines else ""


def _env() -> dict:
    env = dict(os.environ)
    env.update(PATH=f"{Path(sys.executable).parent}{os.pathsep}{env.get('PATH', '')}", COLUMNS="80", LINES="50",
               MPLBACKEND="Agg", NO_COLOR="1", TERM="dumb", PYTHONWARNINGS="ignore")
    env.pop("FORCE_COLOR", None)
    return env


def _commands(body: str):
    """(command, expected output) pairs of a console block."""
    out, cmd, expected = [], None, []
    lines = body.split("\n")
    i = 0
    while i < len(lines):
        line = lines[i]
        if line.startswith("$ "):
            if cmd is not None:
                out.append((cmd, "\n".join(expected)))
            cmd, expected = line[2:], []
            while cmd.endswith("\\") and i + 1 < len(lines):
                i += 1
                cmd = cmd[:-1] + "\n" + lines[i]
        elif cmd is not None:
            expected.append(line)
        i += 1
    if cmd is not None:
        out.append((cmd, "\n".join(expected)))
    return out


def _edit_toml(path: Path, snippet: str) -> None:
    """Set the keys of ``snippet`` (``[section]`` headers, ``key = value`` lines) in the TOML file."""
    lines = path.read_text().split("\n")
    section = ""
    for raw in snippet.split("\n"):
        s = raw.strip()
        if not s or s.startswith("#") or s == "...":
            continue
        if s.startswith("["):
            section = s.strip("[]")
            continue
        key = s.split("=", 1)[0].strip()
        cur, done, last_in_section = "", False, None
        for j, line in enumerate(lines):
            t = line.strip()
            if t.startswith("["):
                cur = t.strip("[]")
            elif cur == section and t.split("=", 1)[0].strip() == key and "=" in t:
                lines[j] = raw.strip()
                done = True
                break
            if cur == section and t:
                last_in_section = j
        if not done:
            if last_in_section is None:
                lines += ["", f"[{section}]"] if section else []
                last_in_section = len(lines) - 1
            lines.insert(last_in_section + 1, raw.strip())
    path.write_text("\n".join(lines))


@contextlib.contextmanager
def _command_server(env: dict, wanted: bool = True):
    """``flapmech`` on ``env``'s PATH served by a process that has imported the command line once
    (tests/docserver.py); each command still runs in a process of its own, in its directory and on
    its pipes. Not ``wanted`` (no command calls flapmech) or ``FLAPMECH_DOCS_FRESH=1``: the console
    script, every command a new interpreter."""
    if not wanted or env.get("FLAPMECH_DOCS_FRESH") == "1":
        yield
        return
    import docserver

    tmp = Path(tempfile.mkdtemp(prefix="flapmech-docs-bin-"))
    sock = tmp / "server.sock"
    with open(tmp / "server.log", "w") as log:
        server = subprocess.Popen([sys.executable, str(Path(__file__).with_name("docserver.py")), str(sock)],
                                  env=env, stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=log)
    try:
        deadline = time.monotonic() + 300
        while not sock.exists():
            if server.poll() is not None or time.monotonic() > deadline:
                raise RuntimeError("the documents' command server did not start:\n"
                                   + (tmp / "server.log").read_text()[-2000:])
            time.sleep(0.05)
        client = tmp / "flapmech"
        client.write_text(docserver.CLIENT.format(python=sys.executable, server=str(sock)))
        client.chmod(0o755)
        env["PATH"] = f"{tmp}{os.pathsep}{env['PATH']}"
        yield
    finally:
        server.terminate()
        server.wait(timeout=60)
        shutil.rmtree(tmp, ignore_errors=True)


def run_document(doc: Path, update: bool = False, workdir: Path | None = None) -> Result:
    """Run ``doc`` in a fresh working directory; the problems found and, with ``update``, the new text."""
    text = doc.read_text(encoding="utf-8")
    res = Result()
    work = Path(workdir or tempfile.mkdtemp(prefix="flapmech-docs-"))
    work.mkdir(parents=True, exist_ok=True)
    if not (work / "examples").exists():
        (work / "examples").symlink_to(ROOT / "examples")
    globs: dict = {"__name__": "__doc__"}
    env = _env()
    where = lambda b: f"{doc.name}:{b.line}"  # noqa: E731
    with _command_server(env, any(b.kind == "console" and _CALLS_FLAPMECH.search(b.text) for b in parse(text))):
        for b in parse(text):
            kind, directive = b.kind, b.directive
            if directive and directive[0] == "not run":
                continue
            if directive and directive[0] == "file":
                target = work / directive[1]
                actual = target.read_text() if target.is_file() else f"<{directive[1]} does not exist>"
                if not matches(b.text, actual):
                    res.problems.append(f"{where(b)}: {directive[1]} is not what the document shows:\n"
                                        + _diff(b.text, actual))
                continue
            if directive and directive[0] == "edit":
                target = work / directive[1]
                if not target.is_file():
                    res.problems.append(f"{where(b)}: edit of {directive[1]}, which no earlier command wrote")
                else:
                    _edit_toml(target, b.text)
                continue
            if kind in UNRUN_KINDS:
                res.problems.append(f"{where(b)}: a ```{kind} block is not run; write it as console/pycon or mark it "
                                    "<!-- not run: why -->")
                continue
            if kind == "console":
                new_body, changed = [], False
                for cmd, expected in _commands(b.text):
                    res.commands += 1
                    t0 = time.perf_counter()
                    proc = subprocess.run(["bash", "-c", cmd], cwd=work, env=env, capture_output=True, text=True,
                                          timeout=600)
                    res.seconds[cmd.split("#")[0].strip()] = time.perf_counter() - t0
                    actual = _clean(proc.stdout + proc.stderr)
                    shown_failure = (expected.strip().split("\n")[-1].startswith("flapmech: ")
                                     if expected.strip() else False)
                    ok = matches(expected, actual) if expected.strip() else True
                    if proc.returncode != 0 and not shown_failure:
                        res.problems.append(f"{where(b)}: `{cmd}` exited {proc.returncode}:\n{actual[-2000:]}")
                    elif not ok:
                        res.problems.append(f"{where(b)}: `{cmd}` printed something else:\n" + _diff(expected, actual))
                    new_body.append(f"$ {cmd}")
                    if ok:
                        new_body += [expected] if expected.strip() else []
                    else:
                        changed = True
                        new_body.append(actual.rstrip("\n"))
                if update and changed:
                    res.replacements.append((b.start, b.end, "\n".join(new_body) + "\n"))
            elif kind == "pycon":
                res.examples += 1
                test = doctest.DocTestParser().get_doctest(b.text, globs, f"{doc.name}:{b.line}", str(doc), b.line - 1)
                report: list[str] = []
                runner = doctest.DocTestRunner(optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
                old, t0 = Path.cwd(), time.perf_counter()
                os.chdir(work)
                try:
                    runner.run(test, out=report.append, clear_globs=False)
                finally:
                    os.chdir(old)
                res.seconds[f"pycon block at line {b.line}"] = time.perf_counter() - t0
                globs.update(test.globs)  # DocTest runs on a copy: the next block sees these names
                if runner.failures:
                    res.problems.append(f"{where(b)}: a Python example failed:\n" + "".join(report)[-3000:])
    for m in re.finditer(r"<!--\s*figure:\s*(\S+)\s*->\s*(\S+)\s*-->", text):
        src, dst = work / m.group(1), ROOT / m.group(2)
        if not src.is_file() or src.stat().st_size < 5000:
            res.problems.append(f"{doc.name}: figure {m.group(1)} was not drawn by the document's commands")
        else:
            res.figures.append((src, dst))
            if not dst.is_file():
                res.problems.append(f"{doc.name}: {m.group(2)} is missing (run tests/rundocs.py --update)")
    if update:
        for start, end, body in sorted(res.replacements, reverse=True):
            text = text[:start] + body + text[end:]
        doc.write_text(text, encoding="utf-8")
        for src, dst in res.figures:
            dst.parent.mkdir(parents=True, exist_ok=True)
            shutil.copyfile(src, dst)
    return res


def _diff(expected: str, actual: str) -> str:
    return "".join(difflib.unified_diff(_clean(expected).splitlines(True), _clean(actual).splitlines(True),
                                        "shown", "printed", n=1))[-3000:]


def main(argv=None) -> int:
    args = list(sys.argv[1:] if argv is None else argv)
    update = "--update" in args
    docs = [a for a in args if a != "--update"] or list(DOCUMENTS)
    bad = 0
    for d in docs:
        res = run_document(ROOT / d if not Path(d).is_absolute() else Path(d), update=update)
        print(f"{d}: {res.commands} commands, {res.examples} Python blocks, {len(res.problems)} problems"
              + (" (outputs rewritten)" if update and res.replacements else ""))
        for p in res.problems:
            print("  " + p.replace("\n", "\n    "))
        slow = sorted(res.seconds.items(), key=lambda kv: -kv[1])[:5]
        print("  slowest: " + "; ".join(f"{k[:60]} {v:.1f} s" for k, v in slow))
        bad += bool(res.problems)
    return 1 if bad else 0


if __name__ == "__main__":
    raise SystemExit(main())
