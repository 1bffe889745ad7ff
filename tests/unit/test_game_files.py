"""Game files at the edges: malformed files are input errors, and the discount and cross-term keys.

Every malformed file (deep nesting, a repeated key, invalid UTF-8, a directory, an unreadable or
empty file, a number beyond a double) is exit 2 with one line on standard error naming the file and
the problem (and a JSON error object with ``--json``), on ``lqgame solve`` and ``lqgame check``,
from a path and from standard input, and an :class:`lqgame.InvalidGameError` through
:func:`lqgame.load_game`. Exit 4 stays for real internal errors (``tests/unit/test_cli.py``). The
keys ``discount``, ``S1``, ``S2`` are validated naming the key, reported by ``check``, and the
``--json`` output of ``solve`` is in the file's own coordinates.
"""

from __future__ import annotations

import io
import json
import os
import subprocess
import sys

import numpy as np
import pytest

import lqgame
from lqgame import InvalidGameError, cli, random_game
from lqgame import game as game_module
from lqgame.game import parse_game, unfolded

from ..conftest import rel
from .test_cli import error_json, one_error_line, run

SCALAR = {"A": [[0.9]], "B1": [[1.0]], "B2": [[0.5]], "Q": [[1.0]], "R1": [[1.0]], "R2": [[4.0]]}


def _text(**changes) -> str:
    return json.dumps({**SCALAR, **changes})


#: name -> (the file's bytes, what the one line must say)
MALFORMED = {
    "deep nesting": (b"[" * 100_000 + b"]" * 100_000, "nested too deeply"),
    "deep nesting in a value": (
        _text()[:-1].encode() + b', "S1": ' + b"[" * 5_000 + b"]" * 5_000 + b"}",
        "nested too deeply",
    ),
    "repeated key": (_text()[:-1].encode() + b', "A": [[0.5]]}', 'repeated key "A"'),
    "repeated key in a nested object": (b'{"A": {"x": 1, "x": 2}}', 'repeated key "x"'),
    "invalid UTF-8": (_text().encode().replace(b"0.9", b"0.9\xff"), "byte 0xff at offset"),
    "UTF-16": (_text().encode("utf-16"), "not valid UTF-8"),
    "empty": (b"", "empty"),
    "only whitespace": (b" \n\t\n", "empty"),
    "overflowing float": (
        _text(Q=[[1.0]]).replace('"Q": [[1.0]]', '"Q": [[1e400]]').encode(),
        "Q at index (0, 0)",
    ),
    "overflowing negative float": (_text().replace("0.5]]", "-2e308]]").encode(), "B2 at index (0, 0)"),
    "overflowing discount": (_text()[:-1].encode() + b', "discount": 1e999}', "discount: the number 1e999"),
    "huge integer": (_text().replace("[[4.0]]", "[[" + "9" * 400 + "]]").encode(), "R2 at index (0, 0)"),
    "integer beyond Python's digit limit": (
        _text().replace("[[4.0]]", "[[" + "7" * 5_000 + "]]").encode(),
        "(5000 digits) is beyond the range of a double",
    ),
}


def _stdin(data: bytes) -> io.TextIOWrapper:
    """A standard input that carries bytes, as a real one does (``.buffer``)."""
    return io.TextIOWrapper(io.BytesIO(data), encoding="utf-8")


def _run_bytes(argv, data: bytes):
    out, err = io.StringIO(), io.StringIO()
    code = cli.main(list(argv), stdin=_stdin(data), stdout=out, stderr=err)
    return code, out.getvalue(), err.getvalue()


@pytest.mark.parametrize("case", sorted(MALFORMED))
@pytest.mark.parametrize("command", ["solve", "check"])
def test_malformed_files_exit_2_with_one_line(case, command, tmp_path):
    data, needle = MALFORMED[case]
    path = tmp_path / "game.json"
    path.write_bytes(data)
    code, out, err = run([command, str(path)])
    assert code == cli.EXIT_INVALID_INPUT and out == ""
    line = one_error_line(err, f"lqgame {command}")
    assert f"error: {path}: " in line and needle in line, line
    code, out, err = run([command, str(path), "--json"])
    assert code == 2 and error_json(out) == {
        "kind": "invalid-input",
        "message": line.split(": error: ", 1)[1],
    }
    # the same from standard input, named <stdin>
    code, out, err = _run_bytes([command, "-", "--json"], data)
    assert code == 2 and error_json(out)["kind"] == "invalid-input"
    line = one_error_line(err, f"lqgame {command}")
    assert "error: <stdin>: " in line and needle.replace("file", "input") in line, line


@pytest.mark.parametrize("case", sorted(MALFORMED))
def test_load_game_refuses_malformed_files_naming_the_problem(case, tmp_path):
    data, needle = MALFORMED[case]
    path = tmp_path / "game.json"
    path.write_bytes(data)
    with pytest.raises(InvalidGameError) as info:
        lqgame.load_game(path)
    message = str(info.value)
    assert message.startswith(f"{path}: ") and needle in message and "\n" not in message
    assert len(message) < 300  # one readable line, never the file's content


def test_the_last_of_repeated_keys_does_not_win_silently():
    # json.loads takes the last value; a game file with "A" twice is refused instead
    text = _text()[:-1] + ', "A": [[0.5]]}'
    assert json.loads(text)["A"] == [[0.5]]
    with pytest.raises(InvalidGameError, match='<string>: repeated key "A"'):
        parse_game(text)


def test_what_json_accepts_still_reads():
    # a UTF-8 byte-order mark (as some editors write), integers, and an integer beyond int64
    game = parse_game(b"\xef\xbb\xbf" + _text(R2=[[4]]).encode())
    assert game.R2.dtype == float and game.R2[0, 0] == 4.0
    big = parse_game(_text(Q=[[100000000000000000000]]))  # numpy alone would store this as an object
    assert big.Q[0, 0] == 1e20
    assert parse_game(_text(discount=1)).discount == 1.0
    # NaN and Infinity (Python's extension of JSON) reach the matrix validation, which names the index
    with pytest.raises(InvalidGameError, match=r"A: expected finite entries; found inf at index \(0, 0\)"):
        parse_game(_text().replace("[[0.9]]", "[[Infinity]]"))


def test_a_directory_and_a_missing_file(tmp_path):
    for command in ("solve", "check"):
        code, out, err = run([command, str(tmp_path), "--json"])
        line = one_error_line(err, f"lqgame {command}")
        assert code == 2 and "cannot read game file (it is a directory)" in line
        assert error_json(out)["kind"] == "invalid-input"
    with pytest.raises(InvalidGameError, match="cannot read game file"):
        lqgame.load_game(tmp_path / "nope.json")
    with pytest.raises(lqgame.InvalidOptionError, match="path: expected a file path"):
        lqgame.load_game(3)  # an int would open that file descriptor


@pytest.mark.skipif(
    not hasattr(os, "geteuid") or os.geteuid() == 0,
    reason="root reads a file whatever its permissions; test_unreadable_file_simulated covers the path",
)
def test_unreadable_file(tmp_path):
    path = tmp_path / "game.json"
    path.write_text(_text(), encoding="utf-8")
    path.chmod(0)
    try:
        code, _, err = run(["check", str(path)])
    finally:
        path.chmod(0o600)
    assert code == 2 and "cannot read game file (Permission denied)" in one_error_line(err, "lqgame check")


def test_unreadable_file_simulated(tmp_path, monkeypatch):
    """The permission error as the operating system raises it (tests may run as root, where chmod does not
    make a file unreadable): ``open`` of lqgame.game raises it."""
    path = tmp_path / "game.json"
    path.write_text(_text(), encoding="utf-8")

    def refuse(file, *args, **kwargs):
        raise PermissionError(13, "Permission denied", str(file))

    monkeypatch.setattr(game_module, "open", refuse, raising=False)
    for command in ("solve", "check"):
        code, out, err = run([command, str(path), "--json"])
        line = one_error_line(err, f"lqgame {command}")
        assert code == 2 and line.endswith(f"{path}: cannot read game file (Permission denied)")
        assert error_json(out)["kind"] == "invalid-input"


def test_unreadable_and_closed_standard_input(monkeypatch):
    class Failing(io.RawIOBase):
        def readable(self):
            return True

        def readinto(self, buffer):
            raise OSError(5, "Input/output error")

    code, out, err = run_stream(["check", "-", "--json"], io.TextIOWrapper(io.BufferedReader(Failing())))
    assert code == 2 and "<stdin>: cannot read standard input (Input/output error)" in one_error_line(
        err, "lqgame check"
    )
    # started with standard input closed: sys.stdin is None
    monkeypatch.setattr(sys, "stdin", None)
    out, err = io.StringIO(), io.StringIO()
    assert cli.main(["solve", "-"], stdout=out, stderr=err) == 2
    assert "standard input is closed" in one_error_line(err.getvalue())


def run_stream(argv, stdin):
    out, err = io.StringIO(), io.StringIO()
    code = cli.main(list(argv), stdin=stdin, stdout=out, stderr=err)
    return code, out.getvalue(), err.getvalue()


def test_a_file_beyond_the_size_cap(tmp_path, monkeypatch):
    path = tmp_path / "game.json"
    path.write_text(_text(), encoding="utf-8")
    size = path.stat().st_size
    monkeypatch.setattr(game_module, "MAX_GAME_FILE_BYTES", size)
    assert lqgame.load_game(path).n == 1  # at the cap: read
    monkeypatch.setattr(game_module, "MAX_GAME_FILE_BYTES", size - 1)
    monkeypatch.setattr(cli.commands, "MAX_GAME_FILE_BYTES", size - 1)
    with pytest.raises(InvalidGameError, match="file larger than"):
        lqgame.load_game(path)
    code, _, err = _run_bytes(["check", "-"], path.read_bytes())
    assert code == 2 and "<stdin>: input larger than" in one_error_line(err, "lqgame check")


def _env():
    return {**os.environ, "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}


def test_real_process_answers_malformed_files_with_exit_2(tmp_path):
    deep = tmp_path / "deep.json"
    deep.write_bytes(MALFORMED["deep nesting"][0])
    out = subprocess.run(
        [sys.executable, "-m", "lqgame", "check", str(deep)],
        capture_output=True,
        text=True,
        env=_env(),
        timeout=120,
    )
    assert out.returncode == 2 and out.stdout == "" and len(out.stderr.splitlines()) == 1
    assert "nested too deeply" in out.stderr and "RecursionError" not in out.stderr
    # a repeated key and invalid UTF-8 through a real pipe, with --json
    for data, needle in (MALFORMED["repeated key"], MALFORMED["invalid UTF-8"]):
        out = subprocess.run(
            [sys.executable, "-m", "lqgame", "solve", "-", "--json"],
            input=data,
            capture_output=True,
            env=_env(),
            timeout=120,
        )
        err = out.stderr.decode()
        assert out.returncode == 2 and len(err.splitlines()) == 1 and needle in err, err
        assert json.loads(out.stdout)["error"]["kind"] == "invalid-input"


# ---------------------------------------------------------------- discount and cross terms
@pytest.mark.parametrize(
    "changes, needle",
    [
        (dict(discount=0), r"discount: expected a number in (0, 1]; found 0"),
        (dict(discount=1.5), r"discount: expected a number in (0, 1]; found 1.5"),
        (dict(discount="0.9"), r"discount: expected a number in (0, 1]; found str '0.9'"),
        (dict(discount=True), r"discount: expected a number in (0, 1]; found bool True"),
        (dict(discount=[[0.9]]), r"discount: expected a number in (0, 1]; found list [[0.9]]"),
        (dict(discount=None), r"discount: expected a number in (0, 1]; found None"),
        (dict(S1=[[0.1, 0.2]]), "S1: expected shape (1, 1)"),
        (dict(S2=[0.1]), "S2: expected a 2-D array"),
        (dict(S1=[["x"]]), "S1: expected a 2-D array of real numbers; found strings"),
    ],
)
def test_discount_and_cross_term_keys_are_validated_naming_file_and_key(changes, needle, tmp_path):
    path = tmp_path / "game.json"
    path.write_text(_text(**changes), encoding="utf-8")
    code, _, err = run(["check", str(path)])
    line = one_error_line(err, "lqgame check")
    assert code == 2 and f"{path}: {needle}" in line, line


def test_non_finite_cross_terms_from_standard_input():
    text = _text()[:-1] + ', "S2": [[NaN]]}'
    code, out, err = run(["solve", "-", "--json"], stdin_text=text)
    assert code == 2 and "<stdin>: S2: expected finite entries" in one_error_line(err)
    assert error_json(out)["kind"] == "invalid-input"


def _cross_game(tmp_path):
    base = random_game(21, 3, 2, 1)
    rng = np.random.default_rng(21)
    game = unfolded(
        base, S1=0.4 * rng.standard_normal((3, 2)), S2=0.3 * rng.standard_normal((3, 1)), discount=0.8
    )
    path = tmp_path / "cross.json"
    lqgame.save_game(game, path)
    return lqgame.load_game(path), base, str(path)


def test_solve_json_is_in_the_users_coordinates(tmp_path):
    game, _, path = _cross_game(tmp_path)
    # (the zero start is zero in the file's inputs, L~0 = -R2^{-1} S2' folded: not admissible here)
    code, out, err = run(["solve", path, "--init", "auto", "--json"])
    obj = json.loads(out)
    assert code == 0 and err == "" and obj["converged"]
    K, L, X = (np.array(obj[k]) for k in ("K", "L", "X"))
    star = lqgame.solve_gare(game)  # K*, L* in the user's coordinates
    assert rel(K, star.K) < 1e-8 and rel(L, star.L) < 1e-8 and rel(X, star.X) < 1e-8
    # ... and not the folded game's, which differ by R1^{-1} S1' and R2^{-1} S2'
    assert rel(game.folded_policy("K", K), K) > 1e-2 and rel(game.folded_policy("L", L), L) > 1e-2
    # the closed-loop eigenvalues are those of sqrt(b) (A - B1 K - B2 L), computed here from the JSON's K, L
    eig = np.array([complex(re, im) for re, im in obj["closed_loop_eigenvalues"]])
    expected = np.linalg.eigvals(np.sqrt(game.discount) * (game.A - game.B1 @ K - game.B2 @ L))
    assert np.allclose(np.sort_complex(eig), np.sort_complex(expected), rtol=1e-10, atol=1e-12)
    assert obj["spectral_radius"] == pytest.approx(np.max(np.abs(expected)), rel=1e-12)
    assert obj["spectral_radius"] < 1
    # every iterate of the history too
    for entry in obj["history"]:
        Ki, Li = np.array(entry["K"]), np.array(entry["L"])
        assert rel(lqgame.value_matrix(game, Ki, Li), np.array(entry["X"])) < 1e-8
    assert obj["game"] == {
        "n": 3,
        "m1": 2,
        "m2": 1,
        "discount": 0.8,
        "cross_terms": True,
        "folded": True,
        "closed_loop": "sqrt(discount) (A - B1 K - B2 L)",
    }
    # the report inside is the folded game's verdict with the user's K*, L*
    assert rel(np.array(obj["report"]["gare"]["K"]), star.K) < 1e-12


def test_check_reports_discount_and_cross_terms(tmp_path):
    game, _, path = _cross_game(tmp_path)
    code, out, err = run(["check", path])
    assert code == 0 and err == ""
    lines = out.splitlines()
    assert lines[1] == "  game: n=3, m1=2, m2=1, discount 0.8, cross terms S1, S2"
    assert (
        "judged on the discounted problem" in lines[2]
        and "rho(sqrt(discount) (A - B1 K - B2 L)) < 1" in lines[2]
    )
    code, out, _ = run(["check", path, "--json"])
    obj = json.loads(out)
    assert obj["game"]["discount"] == 0.8 and obj["game"]["cross_terms"] is True and obj["game"]["folded"]
    star = lqgame.solve_gare(game)
    assert np.array_equal(np.array(obj["gare"]["K"]), star.K)
    # a discount alone, and cross terms alone
    only_discount = tmp_path / "d.json"
    only_discount.write_text(_text(discount=0.5), encoding="utf-8")
    code, out, _ = run(["check", str(only_discount), "--json"])
    assert code == 0 and json.loads(out)["game"]["cross_terms"] is False
    only_cross = tmp_path / "c.json"
    only_cross.write_text(_text(S2=[[0.1]]), encoding="utf-8")
    code, out, _ = run(["check", str(only_cross)])
    assert (
        "  game: n=1, m1=1, m2=1, cross terms S2" in out
        and "judged on the folded game: stabilizing means rho(A" in out
    )
    # a game of the paper's form: the summary as before, and the game member says so
    code, out, _ = run(["check", _plain(tmp_path)])
    assert out.splitlines()[1] == "  game: n=1, m1=1, m2=1" and "judged on" not in out
    code, out, _ = run(["check", _plain(tmp_path), "--json"])
    assert json.loads(out)["game"] == {
        "n": 1,
        "m1": 1,
        "m2": 1,
        "discount": 1.0,
        "cross_terms": False,
        "folded": False,
        "closed_loop": "A - B1 K - B2 L",
    }


def _plain(tmp_path) -> str:
    path = tmp_path / "plain.json"
    path.write_text(_text(), encoding="utf-8")
    return str(path)
