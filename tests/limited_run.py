"""Run ``spikenav ARGV`` in a child process under an address-space limit and measure its peak RSS.

The peak is the child's own: ``VmHWM`` of the process image that runs the command, read by the
child itself as it exits. ``os.wait4``'s ``ru_maxrss`` would not do: Linux keeps the high-water
mark across ``execve``, so a child forked from a large pytest process reports pytest's size.
"""

from __future__ import annotations

import os
import resource
import subprocess
import sys
import tempfile

# Runs the CLI as ``python -m spikenav.cli`` would, then writes the process's peak RSS (bytes) to
# the file named by SPIKENAV_TEST_RSS_FILE, whether the command returns, exits or raises.
_WRAPPER = r"""
import os, runpy, sys
def _hwm():
    try:
        with open("/proc/self/status") as f:
            for line in f:
                if line.startswith("VmHWM:"):
                    return int(line.split()[1]) * 1024
    except OSError:
        pass
    return -1
sys.argv = ["spikenav", *sys.argv[1:]]
try:
    runpy.run_module("spikenav.cli", run_name="__main__", alter_sys=True)
finally:
    with open(os.environ["SPIKENAV_TEST_RSS_FILE"], "w") as f:
        f.write(str(_hwm()))
"""


def run_limited(argv, cwd, as_bytes: int = 3 << 30, timeout: float = 180):
    """Returns (exit code, stderr, peak RSS in bytes; -1 if the child died before it could tell)."""

    def limit():
        resource.setrlimit(resource.RLIMIT_AS, (as_bytes, as_bytes))

    fd, rss_file = tempfile.mkstemp(prefix="spikenav-rss-")
    os.close(fd)
    env = {**os.environ, "SPIKENAV_TEST_RSS_FILE": rss_file}
    try:
        proc = subprocess.run([sys.executable, "-c", _WRAPPER, *map(str, argv)], cwd=cwd, env=env,
                              stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, preexec_fn=limit, timeout=timeout)
        text = open(rss_file).read().strip()
        rss = int(text) if text else -1
    finally:
        os.unlink(rss_file)
    if proc.returncode >= 0 and rss <= 0:  # a child that exited normally always reports its peak
        raise AssertionError(f"spikenav {' '.join(map(str, argv))}: the child did not report its peak RSS")
    return proc.returncode, proc.stderr.decode(errors="replace"), rss
