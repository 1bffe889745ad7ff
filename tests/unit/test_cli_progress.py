"""Progress: the library's ``progress=`` events, and the command's line on a terminal (a pseudo-terminal).

The command draws progress only when standard error is a terminal and ``--quiet`` is not given; the
library calls a ``progress=`` callback, off by default. No test here times anything: that progress
appears before the work ends is shown by reading it from a run that is then stopped.
"""

import fcntl
import io
import os
import pty
import select
import struct
import subprocess
import sys
import termios

import pytest

import lqgame
import lqgame.modelfree
from lqgame import cli, examples, systems
from lqgame.errors import InvalidOptionError
from lqgame.hinf import optimal_level, synthesize
from lqgame.monitor import Progress


def test_solve_reports_each_stage_and_iterate():
    events = []
    r = lqgame.solve(examples.load("zhang_case1"), leader="K", init="auto", progress=events.append)
    stages = [e.stage for e in events]
    assert stages[:2] == ["Assumption 1 report", "init auto: an admissible start"]
    its = [e for e in events if e.stage == "K-leader iterations"]
    assert its[0].count == 0 and its[0].status == ""  # the stage starts, then each iterate from 0
    assert [e.count for e in its[1:]] == list(range(r.iterations + 1))
    assert all(e.total == 10_000 for e in its) and its[-1].status.startswith("residual ")


def test_optimal_level_reports_every_level_test_with_the_bracket():
    events = []
    opt = optimal_level(systems.load("he1"), progress=events.append)
    tests = [e for e in events if e.stage == "gamma* search"]
    assert [e.count for e in tests] == list(range(1, opt.bracket_tests + 1))
    assert tests[-1].status == f"gamma* in [{opt.gamma_lo:.6g}, {opt.gamma_hi:.6g}]"
    design = []
    synthesize(systems.load("he1"), 1.1 * opt.gamma_hi, bracket=opt, progress=design.append)
    assert [e.stage for e in design][-1] == "certifying the closed loop's norm"


def test_modelfree_solve_and_continuation_report_progress():
    events = []
    lqgame.modelfree.solve(examples.load("scalar"), seed=1, max_iter=3, progress=events.append)
    assert events[0] == Progress(stage="model-free L-leader iterations", count=0, total=3)
    assert all(e.status.startswith("estimated distance") for e in events[1:]) and len(events) >= 2
    levels = []
    synthesize(systems.load("toy"), 1.7, method="quasi-newton", progress=levels.append)
    sweep = [e for e in levels if e.stage == "gamma-continuation"]
    assert sweep and sweep[-1].status.endswith("target 1.7")


def test_progress_is_off_by_default_and_must_be_callable():
    assert lqgame.solve(examples.load("scalar")).converged  # no progress=: nothing is called
    with pytest.raises(InvalidOptionError, match="progress: expected a callable; found int"):
        lqgame.solve(examples.load("scalar"), progress=5)
    with pytest.raises(InvalidOptionError, match="progress: expected a callable"):
        optimal_level(systems.load("toy"), progress="yes")


def _run(argv, stderr):
    out = io.StringIO()
    code = cli.main(list(argv), stdin=io.StringIO(""), stdout=out, stderr=stderr)
    return code, out.getvalue()


class _Terminal(io.StringIO):
    """A stream that says it is a terminal (the seam: ``isatty``)."""

    def isatty(self):
        return True


def test_the_command_draws_progress_on_a_terminal_and_erases_it():
    err = _Terminal()
    code, out = _run(["hinf", "he1"], err)
    assert code == 0 and out.startswith("the plant has a measurement")
    drawn = err.getvalue()
    assert "lqgame hinf: gamma* search" in drawn and "gamma* in [" in drawn and " s]" in drawn
    assert drawn.endswith("\r") or "\x1b[A" in drawn or drawn.rstrip(" ").endswith("\r")  # the line erased


def test_no_progress_when_stderr_is_not_a_terminal_or_with_quiet():
    err = io.StringIO()
    assert _run(["hinf", "he1"], err)[0] == 0 and err.getvalue() == ""
    err = _Terminal()
    assert _run(["hinf", "he1", "--quiet"], err)[0] == 0 and err.getvalue() == ""
    err = _Terminal()
    assert _run(["solve", "zhang_case1", "-q", "--json"], err)[0] == 0 and err.getvalue() == ""


def _read_until(fd, needle: bytes, limit: float) -> bytes:
    """What the pseudo-terminal shows until ``needle`` appears (or ``limit`` seconds of silence)."""
    seen = b""
    while needle not in seen:
        ready, _, _ = select.select([fd], [], [], limit)
        if not ready:
            break
        try:
            chunk = os.read(fd, 4096)
        except OSError:
            break
        if not chunk:
            break
        seen += chunk
    return seen


def test_a_real_process_on_a_pseudo_terminal_shows_the_search_of_cbm_while_it_runs():
    """``lqgame hinf cbm`` (tens of seconds): its progress is read from the terminal long before it ends."""
    master, slave = pty.openpty()
    fcntl.ioctl(slave, termios.TIOCSWINSZ, struct.pack("HHHH", 40, 120, 0, 0))  # 40 rows, 120 columns
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1")
    proc = subprocess.Popen(
        [sys.executable, "-m", "lqgame", "hinf", "cbm"],
        stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=slave, env=env,
    )  # fmt: skip
    os.close(slave)
    try:
        seen = _read_until(master, b"standing assumptions", limit=120)
        assert proc.poll() is None, "the run ended before its progress was read"
    finally:
        proc.kill()
        proc.wait()
        os.close(master)
    text = seen.decode("utf-8", "replace")
    assert "lqgame hinf: starting" in text and "lqgame hinf: standing assumptions" in text


def test_a_terminal_that_reports_no_width_still_gets_the_line():
    master, slave = pty.openpty()  # a fresh pseudo-terminal reports 0 columns
    with os.fdopen(slave, "w") as err:
        code, _ = _run(["hinf", "toy"], err)
        err.flush()
        seen = _read_until(master, b"gamma* search", limit=5)
    os.close(master)
    assert code == 0 and b"lqgame hinf: gamma* search" in seen
