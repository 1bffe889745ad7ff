"""The `lqgame` command: exit codes, error kinds, JSON output, and no traceback ever.

Most tests call ``main(argv)`` in-process with captured streams; a few run the real
``python -m lqgame`` and the installed ``lqgame`` script.
"""

import io
import json
import os
import shutil
import subprocess
import sys
from importlib import resources
from pathlib import Path

import numpy as np
import pytest

import lqgame
from lqgame import cli, examples, solve

from ..conftest import NEITHER

EXAMPLES = resources.files("lqgame.examples")


def example(name: str) -> str:
    return str(EXAMPLES / f"{name}.json")


def run(argv, stdin_text=""):
    out, err = io.StringIO(), io.StringIO()
    code = cli.main(list(argv), stdin=io.StringIO(stdin_text), stdout=out, stderr=err)
    return code, out.getvalue(), err.getvalue()


def one_error_line(err: str, prog: str = "lqgame solve") -> str:
    lines = err.splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith(f"{prog}: ") and "Traceback" not in err
    return lines[0]


def error_json(out: str) -> dict:
    obj = json.loads(out)
    assert set(obj["error"]) == {"kind", "message"} and "\n" not in obj["error"]["message"]
    return obj["error"]


@pytest.fixture
def write(tmp_path):
    def _write(obj, name="game.json"):
        path = tmp_path / name
        path.write_text(obj if isinstance(obj, str) else json.dumps(obj), encoding="utf-8")
        return str(path)

    return _write


# ------------------------------------------------------------------ exit 0
def test_solve_success_prints_a_short_summary():
    code, out, err = run(["solve", example("zhang_case1")])
    assert code == cli.EXIT_OK and err == ""
    assert out.startswith("converged after 3 iterations")
    for needle in (
        "reason: converged",
        "L-leader, quasi-newton update",
        "exact follower",
        "Tr(X Sigma) = 1.29722",
        "distance to the GARE solution: ||X - X*||/||X*|| = ",
    ):
        assert needle in out
    assert len(out.splitlines()) < 15


def test_check_success(tmp_path):
    code, out, err = run(["check", example("scalar")])
    assert code == cli.EXIT_OK and err == ""
    assert (
        out.startswith("Assumption 1 holds")
        and "(a1)" in out
        and "(a2)" in out
        and "X* = [[1.505736]]" in out
    )
    code, out, _ = run(["check", example("a2_only"), "--json"])
    rep = json.loads(out)
    assert code == 0 and rep["holds"] and rep["point"] == "upper-value" and rep["leaders"] == ["K"]
    assert (
        rep["a1"] is False and rep["a2"] is True and rep["gare"]["value"] == pytest.approx(-2.26065, abs=1e-5)
    )


def test_json_round_trips_bit_for_bit():
    game = examples.load("ill_conditioned")
    code, out, _ = run(
        ["solve", example("ill_conditioned"), "--update", "natural-gradient", "--max-iter", "40", "--json"]
    )
    assert code == cli.EXIT_NOT_CONVERGED
    obj = json.loads(out)
    ref = solve(game, update="natural-gradient", max_iter=40)
    for name in ("K", "L", "X"):
        arr = np.array(obj[name], dtype=float)
        assert arr.shape == getattr(ref, name).shape and np.array_equal(arr, getattr(ref, name))
    assert obj["value"] == ref.value and obj["iterations"] == ref.iterations == 40
    assert obj["converged"] is False and obj["reason"] == ref.reason
    assert len(obj["history"]) == len(ref.history)
    for entry, it in zip(obj["history"], ref.history):
        assert entry["value"] == it.value and entry["spectral_radius"] == it.spectral_radius
        assert np.array_equal(np.array(entry["X"]), it.X) and np.array_equal(np.array(entry["L"]), it.L)
    assert set(obj["distance_to_gare"]) == {"K", "L", "X"} and obj["report"]["holds"]


def test_no_check_omits_the_report():
    code, out, _ = run(["solve", example("scalar"), "--no-check", "--json"])
    obj = json.loads(out)
    assert code == 0 and obj["report"] is None and obj["distance_to_gare"] is None and obj["converged"]
    code, out, _ = run(["solve", example("scalar"), "--no-check"])
    assert "not computed (--no-check)" in out


def test_stdin_game_and_options_reach_solve():
    text = json.dumps(examples.load("scalar").to_dict())
    code, out, _ = run(
        [
            "solve",
            "-",
            "--leader",
            "K",
            "--update",
            "natural-gradient",
            "--follower",
            "quasi-newton",
            "--tol",
            "1e-9",
            "--init",
            "auto",
            "--json",
        ],
        stdin_text=text,
    )
    obj = json.loads(out)
    assert code == 0 and obj["leader"] == "K" and obj["update"] == "natural-gradient"
    assert obj["follower"] == "quasi-newton" and obj["init"] == "auto"
    assert obj["X"][0][0] == pytest.approx(1.505736, abs=1e-6)


def test_init_auto_rescues_the_K_leader_on_zhang_case1():
    code, _, err = run(["solve", example("zhang_case1"), "--leader", "K"])
    assert code == cli.EXIT_ASSUMPTION and "not admissible" in one_error_line(err)
    code, out, err = run(["solve", example("zhang_case1"), "--leader", "K", "--init", "auto", "--json"])
    obj = json.loads(out)
    assert code == 0 and err == "" and obj["converged"] and obj["distance_to_gare"]["X"] < 1e-10


# ------------------------------------------------------------------ exit 1
def test_not_converged_is_exit_1_with_the_result_and_reason():
    code, out, err = run(
        ["solve", example("ill_conditioned"), "--update", "natural-gradient", "--max-iter", "3"]
    )
    assert code == cli.EXIT_NOT_CONVERGED
    assert out.startswith("NOT converged after 3 iterations") and "max_iter=3 reached" in out
    assert "max_iter=3" in one_error_line(err)


# ------------------------------------------------------------------ exit 2
INVALID_GAMES = {
    "malformed JSON": ('{"A": [[1.0]], "B1": ', "malformed JSON at line 1"),
    "not an object": ("[1, 2]", "expected a JSON object"),
    "missing key": (
        {"A": [[0.5]], "B1": [[1]], "B2": [[1]], "Q": [[1]], "R1": [[1]]},
        "missing required key(s) R2",
    ),
    "unknown key": (
        {"A": [[0.5]], "B1": [[1]], "B2": [[1]], "Q": [[1]], "R1": [[1]], "R2": [[1]], "C": 1},
        "unknown key(s) C",
    ),
    "bad shape": (
        {"A": [[0.5]], "B1": [[1]], "B2": [[1]], "Q": [[1, 0]], "R1": [[1]], "R2": [[1]]},
        "Q: expected shape (1, 1)",
    ),
    "scalar for matrix": (
        {"A": 0.5, "B1": [[1]], "B2": [[1]], "Q": [[1]], "R1": [[1]], "R2": [[1]]},
        "write a 1x1 matrix as [[x]]",
    ),
    "indefinite R2": (
        {"A": [[0.5]], "B1": [[1]], "B2": [[1]], "Q": [[1]], "R1": [[1]], "R2": [[-1]]},
        "R2: expected a positive definite matrix",
    ),
    "asymmetric Q": (
        {
            "A": [[0.5, 0], [0, 0.5]],
            "B1": [[1], [0]],
            "B2": [[0], [1]],
            "Q": [[1, 2], [0, 1]],
            "R1": [[1]],
            "R2": [[1]],
        },
        "Q: expected a symmetric matrix",
    ),
    "string entry": (
        {"A": [["x"]], "B1": [[1]], "B2": [[1]], "Q": [[1]], "R1": [[1]], "R2": [[1]]},
        "A: expected a 2-D array of real numbers; found strings",
    ),
}


@pytest.mark.parametrize("case", sorted(INVALID_GAMES))
@pytest.mark.parametrize("command", ["solve", "check"])
def test_invalid_game_files_exit_2(case, command, write):
    content, needle = INVALID_GAMES[case]
    path = write(content)
    code, out, err = run([command, path])
    assert code == cli.EXIT_INVALID_INPUT and out == ""
    line = one_error_line(err, f"lqgame {command}")
    assert needle in line and path in line
    code, out, err = run([command, path, "--json"])
    assert code == 2 and error_json(out) == {
        "kind": "invalid-input",
        "message": line.split(": error: ", 1)[1],
    }


def test_missing_and_unreadable_files_exit_2(tmp_path):
    code, out, err = run(["solve", str(tmp_path / "nope.json"), "--json"])
    assert code == 2 and "cannot read game file" in one_error_line(err)
    assert error_json(out)["kind"] == "invalid-input"
    code, _, err = run(["check", str(tmp_path)])  # a directory
    assert code == 2 and "cannot read game file" in one_error_line(err, "lqgame check")
    binary = tmp_path / "game.bin"
    binary.write_bytes(b"\xff\xfe\x00\x81")
    code, _, err = run(["solve", str(binary)])
    assert code == 2 and "not a text file" in one_error_line(err)


def test_malformed_stdin_exits_2():
    code, out, err = run(["solve", "-", "--json"], stdin_text="{nope")
    assert code == 2 and "<stdin>: malformed JSON" in one_error_line(err)
    assert error_json(out)["kind"] == "invalid-input"


BAD_OPTIONS = [
    (["--max-iter", "0"], "argument --max-iter: expected a positive integer; found '0'"),
    (["--max-iter", "2.5"], "argument --max-iter: expected a positive integer"),
    (["--step", "-1"], "argument --step: expected a positive finite number"),
    (["--step", "nan"], "argument --step: expected a positive finite number"),
    (["--tol", "abc"], "argument --tol: expected a positive number"),
    (["--zeta", "-0.1"], "argument --zeta: expected a non-negative finite number"),
    (["--leader", "M"], "argument --leader: invalid choice: 'M'"),
    (["--update", "newton"], "argument --update: invalid choice: 'newton'"),
    (["--init", "one"], "argument --init: invalid choice: 'one'"),
    (["--frobnicate"], "unrecognized arguments: --frobnicate"),
    # valid one by one, invalid together: the library refuses the combination
    (["--zeta", "0.1"], "--zeta: applies to --update projected-gradient only"),
    (["--leader", "K", "--update", "projected-gradient"], "it has no K-leader form"),
]


@pytest.mark.parametrize("extra, needle", BAD_OPTIONS, ids=[" ".join(a) for a, _ in BAD_OPTIONS])
def test_bad_options_exit_2_with_one_line(extra, needle):
    code, out, err = run(["solve", example("scalar"), *extra])
    assert code == cli.EXIT_INVALID_INPUT and out == ""
    assert needle in one_error_line(err)
    code, out, _ = run(["solve", example("scalar"), *extra, "--json"])
    assert code == 2 and needle in error_json(out)["message"]


def test_usage_errors_exit_2():
    for argv, needle, prog in (
        ([], "expected a command: solve or check", "lqgame"),
        (["slove", "x.json"], "invalid choice: 'slove'", "lqgame"),
        (["solve"], "required: GAME.json", "lqgame solve"),
        (["check", example("scalar"), "--leader", "K"], "unrecognized arguments", "lqgame check"),
    ):
        code, out, err = run(argv)
        assert code == 2 and out == "" and needle in one_error_line(err, prog)


def test_help_and_version_exit_0(capsys):
    for argv in (["--help"], ["solve", "--help"], ["--version"]):
        with pytest.raises(SystemExit) as exc:
            cli.main(argv)
        assert exc.value.code == 0
    assert lqgame.__version__ in capsys.readouterr().out


# ------------------------------------------------------------------ exit 3
def test_assumption_errors_exit_3():
    code, out, err = run(["solve", example("a2_only"), "--json"])  # (a1) fails: the L-leader is refused
    assert code == cli.EXIT_ASSUMPTION
    assert error_json(out)["kind"] == "assumption" and "--leader K" in one_error_line(err)
    code, out, err = run(["solve", example("zhang_case1"), "--leader", "K", "--json"])  # K0 = 0 inadmissible
    assert code == 3 and error_json(out) == {
        "kind": "assumption",
        "message": one_error_line(err).split(": error: ")[1],
    }


def test_check_failing_assumption_exits_3_with_the_report(write):
    path = write(NEITHER)
    code, out, err = run(["check", path])
    assert code == cli.EXIT_ASSUMPTION and out.startswith("Assumption 1 FAILS")
    assert "neither (a1) nor (a2)" in one_error_line(err, "lqgame check")
    code, out, _ = run(["check", path, "--json"])
    obj = json.loads(out)
    assert (
        code == 3
        and obj["error"]["kind"] == "assumption"
        and obj["holds"] is False
        and obj["point"] == "none"
    )


def test_leaving_the_stabilizing_set_exits_3_with_the_history():
    code, out, err = run(
        ["solve", example("scalar"), "--update", "natural-gradient", "--step", "5", "--json"]
    )
    assert code == cli.EXIT_ASSUMPTION
    obj = json.loads(out)
    assert obj["error"]["kind"] == "not-stabilizing" and "left the stabilizing set" in one_error_line(err)
    assert len(obj["history"]) == 1 and obj["history"][0]["spectral_radius"] < 1


# -------------------------------------------------- never a traceback
@pytest.mark.parametrize(
    "exc, code, kind",
    [
        (RuntimeError("boom"), cli.EXIT_INTERNAL, "internal"),
        (np.linalg.LinAlgError("singular"), cli.EXIT_INTERNAL, "internal"),
        (KeyboardInterrupt(), cli.EXIT_INTERRUPTED, "interrupted"),
    ],
)
def test_unexpected_exceptions_become_one_line(monkeypatch, exc, code, kind):
    def explode(*args, **kwargs):
        raise exc

    monkeypatch.setattr(cli.commands, "solve", explode)
    got, out, err = run(["solve", example("scalar"), "--json"])
    assert got == code and error_json(out)["kind"] == kind
    one_error_line(err)


def test_broken_pipe_exits_quietly():
    class Closed(io.StringIO):
        def write(self, text):
            raise BrokenPipeError(32, "Broken pipe")

    err = io.StringIO()
    code = cli.main(["solve", example("scalar"), "--json"], stdout=Closed(), stderr=err)
    assert code == cli.EXIT_BROKEN_PIPE and err.getvalue() == ""


def test_numerical_warnings_are_reported_not_printed(monkeypatch):
    real = cli.commands.solve

    def warn_then_solve(*args, **kwargs):
        import warnings

        warnings.warn("overflow encountered in matmul", RuntimeWarning, stacklevel=2)
        return real(*args, **kwargs)

    monkeypatch.setattr(cli.commands, "solve", warn_then_solve)
    code, out, err = run(["solve", example("scalar"), "--json"])
    assert (
        code == 0
        and err == ""
        and json.loads(out)["warnings"] == ["RuntimeWarning: overflow encountered in matmul"]
    )


def test_observers_hook_receives_every_iterate(monkeypatch):
    seen = []

    class Observer:
        closed = False

        def __call__(self, it):
            seen.append(it.index)

        def close(self):
            Observer.closed = True

    monkeypatch.setattr(cli.commands, "observers", lambda args, game=None: [Observer()])
    code, out, _ = run(["solve", example("zhang_case1"), "--json"])
    assert code == 0 and seen == list(range(json.loads(out)["iterations"] + 1)) and Observer.closed


# ------------------------------------------------------- real processes
def _env():
    env = dict(os.environ)
    env.update({"OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"})
    return env


def test_python_dash_m_and_import_hygiene():
    out = subprocess.run(
        [sys.executable, "-m", "lqgame", "solve", example("zhang_case2"), "--json"],
        capture_output=True,
        text=True,
        env=_env(),
        timeout=120,
    )
    assert out.returncode == 0 and out.stderr == ""
    assert json.loads(out.stdout)["value"] == pytest.approx(0.3434659, abs=1e-6)
    code = (
        "import sys, lqgame.cli; "
        "print(','.join(m for m in ('rerun', 'matplotlib', 'hypothesis', 'tqdm') if m in sys.modules))"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, env=_env(), timeout=120
    )
    assert out.returncode == 0 and out.stdout.strip() == ""


def test_real_process_errors_and_broken_pipe(tmp_path):
    bad = tmp_path / "bad.json"
    bad.write_text("{", encoding="utf-8")
    out = subprocess.run(
        [sys.executable, "-m", "lqgame", "check", str(bad)],
        capture_output=True,
        text=True,
        env=_env(),
        timeout=120,
    )
    assert out.returncode == 2 and out.stdout == "" and len(out.stderr.splitlines()) == 1
    assert "malformed JSON" in out.stderr and "Traceback" not in out.stderr
    # the reader closes the pipe after a few bytes: no traceback, no "Exception ignored"
    proc = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "lqgame",
            "solve",
            example("ill_conditioned"),
            "--update",
            "natural-gradient",
            "--max-iter",
            "300",
            "--json",
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        env=_env(),
    )
    proc.stdout.read(10)
    proc.stdout.close()
    err = proc.stderr.read().decode()
    proc.wait(timeout=120)
    # the JSON (300 history entries, ~200 kB) is larger than a pipe's buffer, so the write fails
    assert proc.returncode == cli.EXIT_BROKEN_PIPE and err == ""
    assert "Traceback" not in err and "Exception ignored" not in err


def test_installed_console_script():
    script = Path(sys.executable).parent / "lqgame"
    if not script.exists():
        script = shutil.which("lqgame")
    if script is None:
        pytest.skip("the lqgame console script is not installed (run make install)")
    out = subprocess.run(
        [str(script), "check", example("zhang_case1")],
        capture_output=True,
        text=True,
        env=_env(),
        timeout=120,
    )
    assert out.returncode == 0 and out.stdout.startswith("Assumption 1 holds") and out.stderr == ""
    out = subprocess.run(
        [str(script), "solve", example("zhang_case1"), "--max-iter", "-3"],
        capture_output=True,
        text=True,
        env=_env(),
        timeout=120,
    )
    assert out.returncode == 2 and len(out.stderr.splitlines()) == 1 and "--max-iter" in out.stderr
