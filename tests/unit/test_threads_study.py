"""The threads study's busy process dies with the study, however the study ends.

``make bench`` runs the study in a child with a timeout; a timeout or a signal kills the study without
its ``finally``, and a busy loop left behind would keep a core busy after it (and skew every later
measurement on the machine).
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]

STUDY = """
import sys, time
from tests.benchmarks import threads_study
busy = threads_study._busy()
print(busy.pid, flush=True)
time.sleep(60)
"""


def _alive(pid: int) -> bool:
    """Whether ``pid`` runs (a zombie waiting for init to reap it does not; /proc tells them apart)."""
    if os.path.isdir("/proc"):
        try:
            with open(f"/proc/{pid}/stat") as f:
                return f.read().rsplit(")", 1)[1].split()[0] != "Z"
        except FileNotFoundError:
            return False
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    return True


def test_the_busy_process_ends_when_the_study_is_killed():
    study = subprocess.Popen([sys.executable, "-c", STUDY], cwd=ROOT, stdout=subprocess.PIPE, text=True)
    busy = int(study.stdout.readline())
    assert _alive(busy)
    os.kill(study.pid, signal.SIGKILL)
    study.wait()
    deadline = time.monotonic() + 10.0
    while _alive(busy) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert not _alive(busy)
