"""The ``flapmech`` a document's commands call (tests/rundocs.py): each one a process forked from a
server that has imported the command line once, instead of a new interpreter importing it again.

    python tests/docserver.py SOCKET      # the server: serves until it is terminated

The client is :data:`CLIENT`, installed as ``flapmech`` first on the commands' PATH: it hands the
server its arguments, working directory, environment and its stdin, stdout and stderr (over a Unix
socket) and exits with the status of the forked command. The forked process runs ``flapmech ARGV``
as the console script does (:func:`flapmech.cli.main`) in that directory and environment, on those
file descriptors, so what it prints and its exit status are the command's own; only the
interpreter's start and the imports (the command line's, matplotlib's, rich's, pint's) are shared.
The console script itself is run by tests/test_progress.py and tests/test_portable.py.
"""

from __future__ import annotations

import json
import os
import socket
import struct
import sys

#: The ``flapmech`` on the commands' PATH ({python} and {server} are filled in): no site packages,
#: no imports beyond the standard library's, so it starts in a few milliseconds.
CLIENT = r'''#!{python} -S
import json, os, signal, socket, struct, sys
s = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
s.connect({server!r})
msg = json.dumps(dict(argv=sys.argv[1:], cwd=os.getcwd(), env=dict(os.environ))).encode()
socket.send_fds(s, [struct.pack("!I", len(msg)) + msg], [0, 1, 2])

def word():
    data = b""
    while len(data) < 4:
        chunk = s.recv(4 - len(data))
        if not chunk:
            sys.stderr.write("flapmech: the documents' command server went away\n")
            sys.exit(70)
        data += chunk
    return struct.unpack("!i", data)[0]

pid = word()  # the command's process: a signal to this one is passed on to it
for sig in (signal.SIGTERM, signal.SIGINT, signal.SIGHUP, signal.SIGQUIT):
    signal.signal(sig, lambda n, frame: os.kill(pid, n))
sys.exit(word())
'''


def _recv_exactly(conn, n: int) -> bytes:
    data = b""
    while len(data) < n:
        chunk = conn.recv(n - len(data))
        if not chunk:
            raise ConnectionError("client closed the connection")
        data += chunk
    return data


def _run_command(request: dict, fds: list[int]) -> None:
    """In the forked process: become ``flapmech ARGV`` on the client's descriptors; never returns."""
    status = 1
    try:
        for target, fd in zip((0, 1, 2), fds):
            os.dup2(fd, target)
            os.close(fd)
        os.chdir(request["cwd"])
        os.environ.clear()
        os.environ.update(request["env"])
        sys.argv = ["flapmech", *request["argv"]]
        from flapmech.cli import main

        try:
            status = main(request["argv"])
        except SystemExit as exc:
            status = exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 1)
        except BaseException:  # what an uncaught error does in the console script
            import traceback

            traceback.print_exc()
            status = 1
    finally:
        for stream in (sys.stdout, sys.stderr):
            try:
                stream.flush()
            except Exception:
                pass
        os._exit(int(status) & 0xFF)


def _wait(pid: int, conn) -> int:
    """The command's exit code (-N: killed by signal N); a client that is gone (killed, even by
    SIGKILL) takes its command with it, as the end of a process would."""
    import select
    import signal

    while True:
        done, status = os.waitpid(pid, os.WNOHANG)
        if done:
            return os.waitstatus_to_exitcode(status)
        if select.select([conn], [], [], 0.05)[0] and not conn.recv(1):
            os.kill(pid, signal.SIGKILL)
            return os.waitstatus_to_exitcode(os.waitpid(pid, 0)[1])


def serve(path: str) -> None:
    import flapmech  # noqa: F401  first: it pins the CPU-dispatching libraries before numpy loads
    import flapmech.cli
    from flapmech.cli.app import _load_commands

    _load_commands()  # every command's module, imported once here rather than in every command
    # and what most commands import to print a table, parse a unit or draw a figure (MPLBACKEND=Agg)
    import matplotlib.backends.backend_agg  # noqa: F401
    import matplotlib.figure  # noqa: F401
    import pint  # noqa: F401
    import rich.console  # noqa: F401
    import rich.table  # noqa: F401
    server = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
    server.bind(path + ".tmp")
    server.listen(4)
    os.replace(path + ".tmp", path)  # the socket appears once it accepts: the client may connect
    while True:
        conn, _ = server.accept()
        with conn:
            head, fds, _, _ = socket.recv_fds(conn, 4, 3)
            head = head + _recv_exactly(conn, 4 - len(head))
            request = json.loads(_recv_exactly(conn, struct.unpack("!I", head)[0]))
            # a process that waits for the command and reports its status: the server goes back
            # to accepting at once, so a command left running (its client killed) blocks no other
            if os.fork() == 0:
                server.close()
                pid = os.fork()
                if pid == 0:
                    conn.close()
                    _run_command(request, fds)
                for fd in fds:
                    os.close(fd)
                try:
                    conn.sendall(struct.pack("!i", pid))
                    code = _wait(pid, conn)
                    conn.sendall(struct.pack("!i", code if code >= 0 else 128 - code))
                finally:
                    os._exit(0)
            for fd in fds:
                os.close(fd)
        while True:  # reap the waiters that are done
            try:
                if os.waitpid(-1, os.WNOHANG)[0] == 0:
                    break
            except ChildProcessError:
                break


if __name__ == "__main__":
    serve(sys.argv[1])
