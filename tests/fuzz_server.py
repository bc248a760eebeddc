"""Fork server for the fuzz test: runs ``spikenav`` command lines in forked, limited children.

Started as ``python tests/fuzz_server.py``; imports the CLI and its heavy modules once, then
reads one JSON request per line on stdin (``{"argv": [...], "cwd": DIR, "as_bytes": N}``).
For each it forks a child that caps its address space (``RLIMIT_AS``), points stderr at a
file, runs :func:`spikenav.cli.main.main` and exits with its code. The parent waits with
``os.wait4`` and answers one JSON line: exit code (a negative number is the signal that
killed the child, -11 a segfault), the child's peak RSS in bytes, its wall time, its stderr.
Forking keeps an example at tens of milliseconds instead of a second of imports, while each
input still runs in its own process, so a crash or a blow-up is measured, never fatal.
"""

from __future__ import annotations

import json
import os
import resource
import signal
import sys
import tempfile
import time


def _warm_up() -> None:
    import spikenav.cli.main
    from spikenav.cli.main import build_parser

    build_parser()  # imports every command module
    import scipy.sparse.csgraph  # noqa: F401

    import spikenav.formats.authors.legacy
    import spikenav.formats.authors.routes
    import spikenav.formats.modelfile
    import spikenav.model
    import spikenav.sweep  # noqa: F401


def _child(argv, cwd, as_bytes, err_path, timeout) -> None:
    try:
        signal.alarm(int(timeout))  # a hang ends as SIGALRM (exit code -14), reported as a failure
        resource.setrlimit(resource.RLIMIT_AS, (as_bytes, as_bytes))
        os.chdir(cwd)
        fd = os.open(err_path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o644)
        os.dup2(fd, 2)
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, 1)
        sys.stdout = open(1, "w", closefd=False)
        sys.stderr = open(2, "w", closefd=False)
        from spikenav.cli.main import main

        try:
            code = main(argv)
        except SystemExit as exc:  # argparse
            code = exc.code if isinstance(exc.code, int) else 2
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(int(code or 0))
    except BaseException:  # anything escaping main is a failure the test reports
        import traceback

        traceback.print_exc()
        sys.stderr.flush()
        os._exit(99)


def main() -> None:
    _warm_up()
    base = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
    print(json.dumps({"ready": True, "parent_rss": base}), flush=True)
    for line in sys.stdin:
        req = json.loads(line)
        with tempfile.NamedTemporaryFile(prefix="fuzz_err_", delete=False) as tmp:
            err_path = tmp.name
        t0 = time.monotonic()
        pid = os.fork()
        if pid == 0:
            _child(req["argv"], req["cwd"], int(req["as_bytes"]), err_path, req.get("timeout", 60))
        _, status, usage = os.wait4(pid, 0)
        wall = time.monotonic() - t0
        with open(err_path, errors="replace") as fh:
            err = fh.read()
        os.unlink(err_path)
        print(
            json.dumps(
                {
                    "code": os.waitstatus_to_exitcode(status),
                    "rss": usage.ru_maxrss * 1024,
                    "wall": wall,
                    "stderr": err[-4000:],
                }
            ),
            flush=True,
        )


class ForkServer:
    """Client side: start the server, run command lines, read back measured results.

    ``run(argv, cwd)`` returns ``{"code", "rss", "wall", "stderr"}`` with ``rss`` the child's
    peak RSS *over the server's own* (the pages a fork starts with).
    """

    def __init__(self, as_bytes: int = 3 << 30, timeout: float = 60.0):
        import subprocess

        self.as_bytes, self.timeout = as_bytes, timeout
        env = {**os.environ, "OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}
        self.proc = subprocess.Popen(
            [sys.executable, os.path.abspath(__file__)],
            env=env,
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            text=True,
        )
        self.base = json.loads(self.proc.stdout.readline())["parent_rss"]

    def run(self, argv, cwd) -> dict:
        self.proc.stdin.write(
            json.dumps(
                {"argv": [str(a) for a in argv], "cwd": str(cwd), "as_bytes": self.as_bytes, "timeout": self.timeout}
            )
            + "\n"
        )
        self.proc.stdin.flush()
        result = json.loads(self.proc.stdout.readline())
        result["rss"] = max(0, result["rss"] - self.base)
        return result

    def close(self) -> None:
        self.proc.stdin.close()
        self.proc.wait(timeout=30)


if __name__ == "__main__":
    main()
