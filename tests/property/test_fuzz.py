"""Fuzz: malformed input raises InvalidGameError and nothing else; games outside Assumption 1 are refused.

- every malformed game (wrong shapes, asymmetric matrices, indefinite or singular
  ``R1``, ``R2``, ``Sigma``, NaN/inf, ragged or non-numeric entries, a missing matrix)
  raises :class:`lqgame.InvalidGameError` naming the matrix, through the constructor,
  :meth:`LQGame.from_dict` and :func:`lqgame.load_game`;
- every well-formed game that violates Assumption 1 (not stabilizable, no stabilizing
  GARE solution, or a stabilizing point where neither (a1) nor (a2) holds) makes
  :func:`lqgame.solve` raise :class:`lqgame.AssumptionError` for either leader and
  every update, never return a result;
- the ``lqgame`` command answers the first with exit 2, the second with exit 3, and
  either with exactly one line on standard error (and, with ``--json``, an error object).
"""

import io
import json

import pytest
from hypothesis import example, given
from hypothesis import strategies as st

from lqgame import AssumptionError, InvalidGameError, LQGame, assumption_report, load_game, save_game, solve
from lqgame.strategies import malformed_game_data, violating_games

from .conftest import budget


def _names_the_matrix(message: str, defect: str) -> bool:
    kind, name = defect.split(":")
    if kind == "missing-matrix":
        return "missing required key" in message and name in message
    return message.startswith(f"{name}:") or f" {name}:" in message


@budget(500)
@given(case=malformed_game_data())
def test_malformed_games_raise_invalid_game_error_naming_the_matrix(case):
    data, defect = case
    with pytest.raises(InvalidGameError) as info:
        LQGame.from_dict(data)
    assert _names_the_matrix(str(info.value), defect), (defect, str(info.value))
    assert "\n" not in str(info.value)
    if not defect.startswith("missing-matrix"):
        with pytest.raises(InvalidGameError):
            LQGame(**data)


@budget(200)
@given(case=malformed_game_data(json_safe=True))
def test_malformed_game_files_raise_invalid_game_error(case, tmp_path_factory):
    data, defect = case
    path = tmp_path_factory.mktemp("games") / "game.json"
    path.write_text(json.dumps(data))  # NaN and infinity become JSON's NaN / Infinity
    with pytest.raises(InvalidGameError) as info:
        load_game(path)
    message = str(info.value)
    assert message.startswith(str(path)) and _names_the_matrix(message.split(": ", 1)[1], defect), message


@pytest.mark.parametrize("data", [None, [], "A", 3.0, [[1.0]], {"A": [[1.0]]}])
def test_non_mapping_or_incomplete_game_data(data):
    with pytest.raises(InvalidGameError):
        LQGame.from_dict(data)


# Found by this property while the core's GARE solver was being changed to a doubling algorithm: on these
# two games assumption_report raised (an overflow warning in the doubling iteration for B = 0; a singular
# LU warning when the players' inputs cancel) instead of reporting that Assumption 1 fails.
ZERO_INPUTS = LQGame(
    A=[[-1.0657012537521027]],
    B1=[[0.0]],
    B2=[[0.0]],
    Q=[[1.2808453008865641]],
    R1=[[0.5158080884961935]],
    R2=[[0.5174516949052136]],
)
CANCELLING_INPUTS = LQGame(
    A=[[-0.1631126794855708, 0.4889348353234039], [1.1278563948552178, 0.7379606483486763]],
    B1=[[0.3963914059686519], [-0.43969099585529087]],
    B2=[[0.4759025330535227], [-0.5278874757060377]],
    Q=[[-1.4408694787076015, 0.28358887328112836], [0.28358887328112836, -1.004855207619008]],
    R1=[[0.5205002939524384]],
    R2=[[0.7502544009700023]],
)


@budget(200)
@example(case=(ZERO_INPUTS, "not-stabilizable"), leader="L", update="quasi-newton")
@example(case=(CANCELLING_INPUTS, "no-stabilizing-solution"), leader="L", update="quasi-newton")
@given(
    case=violating_games(),
    leader=st.sampled_from(["L", "K"]),
    update=st.sampled_from(["quasi-newton", "natural-gradient", "gradient"]),
)
def test_games_outside_assumption_1_are_refused(case, leader, update):
    game, kind = case
    rep = assumption_report(game)
    assert not rep.holds
    if kind == "not-stabilizable":
        assert not rep.stabilizable and not rep.has_stabilizing_solution
    elif kind == "no-stabilizing-solution":
        assert rep.stabilizable and not rep.has_stabilizing_solution
    else:
        assert rep.has_stabilizing_solution and rep.point == "none", rep.reason
    with pytest.raises(AssumptionError) as info:
        solve(game, leader=leader, update=update)
    assert "\n" not in str(info.value)


# ------------------------------------------------------------ the command line
def _run_cli(argv, stdin_text=""):
    from lqgame.cli import main

    out, err = io.StringIO(), io.StringIO()
    code = main(argv, stdin=io.StringIO(stdin_text), stdout=out, stderr=err)
    return code, out.getvalue(), err.getvalue()


def _one_stderr_line(err: str) -> bool:
    return err.count("\n") == 1 and err.endswith("\n") and "Traceback" not in err and err.startswith("lqgame")


@budget(200)
@given(
    case=malformed_game_data(json_safe=True),
    command=st.sampled_from(["solve", "check"]),
    as_json=st.booleans(),
    via_stdin=st.booleans(),
)
def test_command_line_answers_malformed_games_with_exit_2_and_one_line(
    case, command, as_json, via_stdin, tmp_path_factory
):
    data, defect = case
    text = json.dumps(data)
    if via_stdin:
        argv, stdin_text = [command, "-"], text
    else:
        path = tmp_path_factory.mktemp("cli") / "game.json"
        path.write_text(text)
        argv, stdin_text = [command, str(path)], ""
    code, out, err = _run_cli(argv + (["--json"] if as_json else []), stdin_text)
    assert code == 2, (defect, code, err)
    assert _one_stderr_line(err), err
    assert _names_the_matrix(err.split(": ", 2)[-1].split(": ", 1)[-1], defect) or defect.split(":")[1] in err
    if as_json:
        assert json.loads(out)["error"]["kind"] == "invalid-input"
    else:
        assert out == ""


@budget(100)
@given(
    case=violating_games(),
    command=st.sampled_from(["solve", "check"]),
    leader=st.sampled_from(["L", "K"]),
    as_json=st.booleans(),
)
def test_command_line_answers_games_outside_assumption_1_with_exit_3_and_one_line(
    case, command, leader, as_json, tmp_path_factory
):
    game, kind = case
    path = tmp_path_factory.mktemp("cli") / "game.json"
    save_game(game, path)
    argv = (
        [command, str(path)]
        + (["--leader", leader] if command == "solve" else [])
        + (["--json"] if as_json else [])
    )
    code, out, err = _run_cli(argv)
    assert code == 3, (kind, code, err)
    assert _one_stderr_line(err), err
    if as_json:
        # a GARE whose stable subspace's U1 is singular and one singular to within eps cond(U1) >= 1e-2
        # are the same to double precision (error_model.resolvable): with a pencil clear of the unit
        # circle that is reported as not resolved at this scale, exit 3 all the same
        allowed = ("assumption", "unresolved") if kind == "no-stabilizing-solution" else ("assumption",)
        assert json.loads(out)["error"]["kind"] in allowed, (kind, out)


@pytest.mark.parametrize(
    "argv, stdin_text",
    [
        (["solve", "/nonexistent/game.json"], ""),
        (["check", "-"], "{not json"),
        (["check", "-"], "[1, 2, 3]"),
        (["solve", "-", "--leader", "M"], "{}"),
        (["solve", "-", "--tol", "-1"], "{}"),
        (["frobnicate"], ""),
        ([], ""),
    ],
)
def test_command_line_answers_bad_invocations_with_exit_2_and_one_line(argv, stdin_text):
    code, _out, err = _run_cli(argv, stdin_text)
    assert code == 2 and _one_stderr_line(err), (code, err)
