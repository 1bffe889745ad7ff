"""Inputs checked before any work: output paths, levels, options that do not apply; messages in flags."""

import io
import json

import pytest

from lqgame import cli
from lqgame.cli import commands
from lqgame.errors import AssumptionError, Option


def run(argv):
    out, err = io.StringIO(), io.StringIO()
    code = cli.main(list(argv), stdin=io.StringIO(""), stdout=out, stderr=err)
    return code, out.getvalue(), err.getvalue()


def test_record_to_a_directory_or_a_missing_folder_is_refused_before_the_solve(tmp_path, monkeypatch):
    ran = []
    monkeypatch.setattr(commands, "solve", lambda *a, **k: ran.append(1))
    (tmp_path / "run.rrd").mkdir()
    code, out, err = run(["solve", "scalar", "--record", str(tmp_path / "run.rrd"), "--json"])
    assert code == 2 and "--record:" in err and "is a directory" in json.loads(out)["error"]["message"]
    code, _, err = run(["solve", "scalar", "--record", str(tmp_path / "a" / "b" / "run.rrd")])
    assert code == 2 and "does not exist (lqgame creates no folders)" in err
    assert not ran and not (tmp_path / "a").exists()


def test_a_recording_that_fails_after_the_solve_keeps_the_result(monkeypatch):
    class Failing:
        def __call__(self, it):
            pass

        def close(self):
            raise OSError(28, "No space left on device")

    monkeypatch.setattr(commands, "observers", lambda args, game=None: [Failing()])
    code, out, err = run(["solve", "zhang_case1", "--json"])
    data = json.loads(out)
    assert code == 2 and data["converged"] and data["X"]  # the result is printed
    assert "No space left on device" in data["error"]["message"] and "result of the run is printed" in err


@pytest.mark.parametrize("gamma", ["1e160", "inf", "nan", "1e-200", "0"])
def test_absurd_or_infinite_levels_exit_2_by_flag(gamma):
    code, _, err = run(["hinf", "toy", "--gamma", gamma])
    assert code == 2 and "argument --gamma: expected" in err and "Traceback" not in err


def test_the_largest_accepted_level_designs():
    code, out, err = run(["hinf", "toy", "--gamma", "1e77", "--json"])
    assert code == 0, err
    assert json.loads(out)["converged"]


@pytest.mark.parametrize(
    "argv, needle",
    [
        (["hinf", "toy", "--tol", "1e-8"], "--tol: applies to the leaders"),
        (["hinf", "toy", "--tol", "1e-8", "--max-iter", "5"], "--tol and --max-iter: apply to the leaders"),
        (["solve", "scalar", "--tol", "5"], "argument --tol: expected a relative tolerance in (0, 1)"),
        (["solve", "scalar", "--zeta", "0.1"], "--zeta: applies to --update projected-gradient only"),
    ],
)
def test_options_that_do_not_apply_are_refused_by_flag(argv, needle):
    code, out, err = run(argv)
    assert code == 2 and out == "" and needle in err


def test_the_leaders_still_take_tol_in_hinf():
    code, _, err = run(["hinf", "toy", "--method", "quasi-newton", "--tol", "1e-9", "--json"])
    assert code == 0, err


def test_command_line_messages_name_flags_and_python_messages_keywords(monkeypatch):
    def refuse(*args, **kwargs):
        raise AssumptionError("the start is not admissible; try {init}", init=Option("init", "auto"))

    monkeypatch.setattr(commands, "solve", refuse)
    code, _, err = run(["solve", "zhang_case1"])
    assert code == 3 and err.strip().endswith("try --init auto") and "init='auto'" not in err
    exc = AssumptionError("try {init}", init=Option("init", "auto"))
    assert str(exc) == "try init='auto'" and str(exc.for_command_line()) == "try --init auto"
    assert str(AssumptionError("{n}", n=Option("max_iter", 5)).for_command_line()) == "--max-iter 5"


def test_counts_are_worded_in_the_right_number(tmp_path):
    game = {"A": [[0.5]], "B1": [[1.0]], "B2": [[1.0]], "Q": [[1.0]], "R1": [[1.0]], "R2": [[1.0, 0], [0, 1]]}
    path = tmp_path / "g.json"
    path.write_text(json.dumps(game), encoding="utf-8")
    code, _, err = run(["check", str(path)])
    assert code == 2 and "B2 has 1 column)" in err
