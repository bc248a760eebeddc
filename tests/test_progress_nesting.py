"""Progress bars: a bar opened inside another (the MuJoCo truth inside ``train``) shows as a
second line of the same display on a terminal, instead of failing (rich allows one live display)."""

from __future__ import annotations

import os
import pty
import subprocess
import sys

CODE = r"""
from spikenav.cli.progress import progress_bar
with progress_bar("outer-training", 2) as up:
    with progress_bar("inner-truth", 3) as inner:
        import time
        for _ in range(3):
            inner()
            time.sleep(0.15)  # rich redraws at 10 Hz: the inner line is on screen
    up(); up()
print("finished-ok", flush=True)
"""


def run_on_a_terminal(code: str) -> tuple[int, str]:
    master, slave = pty.openpty()
    p = subprocess.Popen([sys.executable, "-c", code], stdin=slave, stdout=slave, stderr=slave, close_fds=True)
    os.close(slave)
    out = b""
    while True:
        try:
            chunk = os.read(master, 4096)
        except OSError:
            break
        if not chunk:
            break
        out += chunk
    os.close(master)
    return p.wait(timeout=60), out.decode("utf-8", "replace")


def test_nested_bar_is_a_second_line_of_the_shown_display():
    rc, out = run_on_a_terminal(CODE)
    assert rc == 0, out
    assert "finished-ok" in out and "outer-training" in out and "inner-truth" in out
    assert "2/2" in out and "LiveError" not in out and "Traceback" not in out


def test_no_terminal_no_bar():
    p = subprocess.run([sys.executable, "-c", CODE], capture_output=True, text=True, timeout=60)
    assert p.returncode == 0 and p.stdout.strip() == "finished-ok" and p.stderr == ""
